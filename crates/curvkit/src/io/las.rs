//! ASPRS LAS 1.0–1.4 and LAZ point clouds, read through the `las` crate (LAZ through its `laz`
//! feature, laz-rs, a port of LASzip).
//!
//! Every point record stores its coordinates as 32-bit integers `X Y Z`; the world coordinate is
//! `X · scale + offset` with the scale and offset of the public header block (LAS 1.4 R15, §2.4,
//! "X, Y, and Z scale factors" and "offsets"). The `las` crate applies them in f64, and the cloud
//! keeps f64, so a georeferenced coordinate such as 500000.123 with scale 0.001 survives to every
//! output exactly as it was quantised. Point formats 0–10 (R15 §2.6–2.16) all start with the
//! coordinates; everything else a record holds (intensity, returns, classification, GPS time,
//! colour, waveforms) is not read, so a cloud costs 24 bytes a point whatever the format.
//!
//! The points are decoded in chunks of [`CHUNK_POINTS`] records, with [`Progress`] advanced per
//! chunk: memory is the output arrays plus one chunk of raw records, never a copy of the file.
//! An uncompressed file must hold the records its header counts (checked against the file size
//! before anything is allocated); a LAZ file's count cannot be checked that way, since the
//! compressed size says little about the point count, so its output grows as points decode, to
//! at most twice their decoded size.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use las::{PointData, PointDataBuilder, Reader};

use crate::surface::point_cloud::PointCloud;
use crate::{Error, Progress, Result};

/// Records decoded per chunk: big enough that the per-chunk overhead vanishes, small enough
/// (about 2 MiB of the largest records, format 10's 67 bytes) to keep the raw buffer small.
pub const CHUNK_POINTS: u64 = 1 << 15;

/// Most bytes of decoded records one chunk holds.
const CHUNK_BYTES: u64 = 1 << 26;

/// Records per chunk for records of `record_len` bytes: [`CHUNK_POINTS`], fewer for records so
/// long that the chunk's buffer would pass [`CHUNK_BYTES`]. Why: a record length is any u16,
/// and 2¹⁵ records of 65,535 bytes, which a small forged LAZ header can declare, are a 2 GB
/// buffer.
fn chunk_points(record_len: u64) -> u64 {
    CHUNK_POINTS.min((CHUNK_BYTES / record_len.max(1)).max(1))
}

const FORMAT: &str = "las";

/// Reads a `.las` or `.laz` file's points (see the module docs).
///
/// Errors: not a LAS file (no `LASF` signature), a version or point format the `las` crate does
/// not read, a truncated file, a count of points the file cannot hold, non-finite coordinates.
pub fn read_las_points(path: &Path, progress: &dyn Progress) -> Result<PointCloud> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    read_las(BufReader::new(file), file_len, progress)
}

/// The points of LAS or LAZ bytes, as [`read_las_points`] reads a file.
pub fn parse_las_points(bytes: &[u8], progress: &dyn Progress) -> Result<PointCloud> {
    read_las(
        std::io::Cursor::new(bytes.to_vec()),
        bytes.len() as u64,
        progress,
    )
}

/// [`decode_las`], a panic of the decoders turned into an error. Why: `las` and `laz` panic on
/// some corrupt files (fuzzing found a LAZ item list without items, and arithmetic-decoder
/// checks that fire in debug builds), and a corrupt input must end in a one-line error.
fn read_las<R: Read + Seek + Send + Sync + 'static>(
    source: R,
    file_len: u64,
    progress: &dyn Progress,
) -> Result<PointCloud> {
    let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        decode_las(source, file_len, progress)
    }));
    decoded.unwrap_or_else(|panic| {
        let reason = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("the decoder failed");
        Err(Error::format(
            FORMAT,
            format!("corrupt point data: {reason}"),
        ))
    })
}

fn decode_las<R: Read + Seek + Send + Sync + 'static>(
    mut source: R,
    file_len: u64,
    progress: &dyn Progress,
) -> Result<PointCloud> {
    check_header(&mut source, file_len)?;
    let mut reader = Reader::new(source).map_err(las_error)?;
    let header = reader.header();
    let declared = header.number_of_points();
    let record_len = u64::from(header.point_format().len());
    let compressed = header.point_format().is_compressed;
    if declared == 0 {
        return Err(Error::Empty(format!(
            "{FORMAT}: the header counts no points"
        )));
    }
    if !compressed && declared.saturating_mul(record_len) > file_len {
        return Err(Error::format(
            FORMAT,
            format!(
                "the header counts {declared} points of {record_len} bytes, more than the \
                 file's {file_len} bytes hold"
            ),
        ));
    }
    let reserve = if compressed {
        declared.min(CHUNK_POINTS)
    } else {
        declared
    };
    let mut positions = Vec::with_capacity(usize_of(reserve)? * 3);
    let mut chunk = PointDataBuilder::new().for_header(reader.header()).build();
    progress.start("reading points", declared);
    let mut read = 0u64;
    while read < declared {
        let want = (declared - read).min(chunk_points(record_len));
        let got = reader.fill_points(want, &mut chunk).map_err(|e| {
            Error::format_at(
                FORMAT,
                format!("the header counts {declared} points: {}", las_message(e)),
                format!("point {read}"),
            )
        })?;
        if got == 0 {
            break;
        }
        append_positions(&chunk, &mut positions);
        read += got;
        progress.advance(got);
    }
    progress.finish();
    if read != declared {
        return Err(Error::format(
            FORMAT,
            format!("the header counts {declared} points, the file holds {read}"),
        ));
    }
    PointCloud::from_flat(3, positions)
}

/// Refuses what the `las` crate would trust from a forged header (`file_len` bytes in all):
/// - a point count whose records would end beyond 2⁶⁴ bytes. The crate computes where the
///   records end as offset + count × record length in u64
///   (`las::raw::Header::offset_to_end_of_points`), which a forged count overflows; both counts
///   of a LAS 1.4 header (the legacy 32-bit one and the 64-bit one, R15 Table 2) are checked,
///   since either may be the one used;
/// - a LAS 1.4 extended VLR longer than the file: the crate sizes its buffer from the record's
///   64-bit length before reading it (a fuzzed file asked for 6.8 · 10¹⁸ bytes and aborted);
/// - a LAZ chunk table counting more chunks than the file has bytes: `laz` reserves 16 bytes per
///   counted chunk before decoding the table (a fuzzed file asked for 66 GB);
/// - a layered LAZ chunk (point formats 6–10) whose layers are longer than the file:
///   `laz` allocates each layer's stated size before reading it (fuzzed files asked for
///   2.5 GB).
fn check_header<R: Read + Seek>(source: &mut R, file_len: u64) -> Result<()> {
    let raw = las::raw::Header::read_from(&mut *source).map_err(las_error)?;
    if let Some(evlr) = raw.evlr.filter(|e| e.number_of_evlrs > 0) {
        check_first_evlr(source, evlr.start_of_first_evlr, file_len)?;
    }
    // the compression bits of the point format (LAZ's convention, bit 7 or bit 6)
    if raw.point_data_record_format & 0xc0 != 0 {
        check_chunk_table(source, u64::from(raw.offset_to_point_data), file_len)?;
        check_layered_chunks(source, &raw, file_len)?;
    }
    source
        .seek(SeekFrom::Start(0))
        .map_err(|e| Error::format(FORMAT, e.to_string()))?;
    let record = u64::from(raw.point_data_record_length);
    let offset = u64::from(raw.offset_to_point_data);
    let large = raw.large_file.map(|l| l.number_of_point_records);
    for count in std::iter::once(u64::from(raw.number_of_point_records)).chain(large) {
        if count
            .checked_mul(record)
            .and_then(|bytes| bytes.checked_add(offset))
            .is_none()
        {
            return Err(Error::format(
                FORMAT,
                format!(
                    "the header counts {count} points of {record} bytes, more than any file \
                     holds (a lying count)"
                ),
            ));
        }
    }
    Ok(())
}

/// Bytes of an extended VLR's header (LAS 1.4 R15 Table 24); its 64-bit record length follows
/// the reserved word, the user ID and the record ID, 20 bytes in.
const EVLR_HEADER: u64 = 60;
const EVLR_LENGTH_AT: u64 = 20;

/// Refuses a first extended VLR at `start` whose record would end past the file's `file_len`
/// bytes (one the file cuts short before its length is also left to the crate's own error).
fn check_first_evlr<R: Read + Seek>(source: &mut R, start: u64, file_len: u64) -> Result<()> {
    let Some(length) = start
        .checked_add(EVLR_LENGTH_AT)
        .and_then(|at| u64_at(source, at))
    else {
        return Ok(());
    };
    let end = start
        .checked_add(EVLR_HEADER)
        .and_then(|e| e.checked_add(length));
    if end.is_none_or(|end| end > file_len) {
        return Err(Error::format(
            FORMAT,
            format!(
                "the extended VLR at byte {start} declares {length} bytes, more than the file's \
                 {file_len} bytes hold"
            ),
        ));
    }
    Ok(())
}

/// Refuses a LAZ chunk table (LASzip: the i64 at the start of the point data gives its offset,
/// or −1 when the last 8 bytes of the file give it; the table starts with a u32 version and
/// the u32 number of chunks) that counts more chunks than the file's `file_len` bytes, each
/// chunk taking at least one. A table the file does not hold is left to `laz`'s own error.
fn check_chunk_table<R: Read + Seek>(source: &mut R, point_data: u64, file_len: u64) -> Result<()> {
    let Some(header) =
        chunk_table_offset(source, point_data, file_len).and_then(|at| u64_at(source, at))
    else {
        return Ok(());
    };
    let chunks = header >> 32;
    if chunks > file_len {
        return Err(Error::format(
            FORMAT,
            format!(
                "the LAZ chunk table counts {chunks} chunks, more than the file's {file_len} \
                 bytes hold"
            ),
        ));
    }
    Ok(())
}

/// LASzip's VLR (user ID `laszip encoded`, record 22204) and where its item list starts in its
/// data: after the compressor, coder, version, options, chunk size and the special EVLRs'
/// count and offset (34 bytes).
const LASZIP_USER: &[u8] = b"laszip encoded";
const LASZIP_RECORD: u16 = 22204;
const LASZIP_ITEMS_AT: usize = 32;
/// A VLR's header: reserved, user ID, record ID, length after the header, description.
const VLR_HEADER: u64 = 54;

/// The layers per chunk of a LASzip item that is compressed in layers (LAS 1.4's point
/// formats 6–10, item types 10–14: the point's nine, RGB's one, RGB and NIR's two, the wave
/// packet's one, one per extra byte), `None` for the pointwise items of formats 0–5.
fn layers_of_item(item_type: u16, size: u16) -> Option<u64> {
    match item_type {
        10 => Some(9),
        11 | 13 => Some(1),
        12 => Some(2),
        14 => Some(u64::from(size)),
        _ => None,
    }
}

/// The item list of the file's LASzip VLR as (type, size) pairs, if the VLRs can be read.
fn laszip_items<R: Read + Seek>(source: &mut R, raw: &las::raw::Header) -> Option<Vec<(u16, u16)>> {
    let mut at = u64::from(raw.header_size);
    for _ in 0..raw.number_of_variable_length_records.min(1 << 16) {
        let mut header = [0u8; VLR_HEADER as usize];
        source.seek(SeekFrom::Start(at)).ok()?;
        source.read_exact(&mut header).ok()?;
        let record = u16::from_le_bytes([header[18], header[19]]);
        let length = u16::from_le_bytes([header[20], header[21]]);
        if header[2..2 + LASZIP_USER.len()] == *LASZIP_USER && record == LASZIP_RECORD {
            let mut data = vec![0u8; usize::from(length)];
            source.read_exact(&mut data).ok()?;
            let count = data.get(LASZIP_ITEMS_AT..LASZIP_ITEMS_AT + 2)?;
            let count = usize::from(u16::from_le_bytes([count[0], count[1]]));
            return (0..count)
                .map(|i| {
                    let item =
                        data.get(LASZIP_ITEMS_AT + 2 + 6 * i..LASZIP_ITEMS_AT + 8 + 6 * i)?;
                    Some((
                        u16::from_le_bytes([item[0], item[1]]),
                        u16::from_le_bytes([item[2], item[3]]),
                    ))
                })
                .collect();
        }
        at += VLR_HEADER + u64::from(length);
    }
    None
}

/// Walks the chunks of a layered LAZ file (LASzip 3: each chunk holds its first point raw, the
/// u32 count of its points, the u32 byte count of every layer, then the layers) and refuses a
/// chunk whose layers end past the chunk table, or the file's end without one. A file this walk
/// cannot follow (no LASzip VLR, pointwise items, a chunk header cut short) is left to `laz`.
fn check_layered_chunks<R: Read + Seek>(
    source: &mut R,
    raw: &las::raw::Header,
    file_len: u64,
) -> Result<()> {
    let Some(items) = laszip_items(source, raw) else {
        return Ok(());
    };
    let layers: Option<Vec<u64>> = items
        .iter()
        .map(|&(t, size)| layers_of_item(t, size))
        .collect();
    let Some(layers) = layers.map(|l| l.iter().sum::<u64>()).filter(|&l| l > 0) else {
        return Ok(());
    };
    let first_point: u64 = items.iter().map(|&(_, size)| u64::from(size)).sum();
    let point_data = u64::from(raw.offset_to_point_data);
    let table = chunk_table_offset(source, point_data, file_len)
        .filter(|&t| t > point_data && t <= file_len)
        .unwrap_or(file_len);
    let header = first_point + 4 + 4 * layers;
    let mut sizes = vec![0u8; usize::try_from(4 * layers).unwrap_or(usize::MAX)];
    let mut chunk = point_data + 8;
    while chunk.saturating_add(header) <= table {
        let read = source
            .seek(SeekFrom::Start(chunk + first_point + 4))
            .and_then(|_| source.read_exact(&mut sizes));
        if read.is_err() {
            return Ok(());
        }
        let bytes: u64 = sizes
            .chunks_exact(4)
            .map(|b| u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
            .sum();
        let end = chunk + header + bytes;
        if end > table {
            return Err(Error::format(
                FORMAT,
                format!(
                    "the LAZ chunk at byte {chunk} declares {bytes} bytes of layers, more than \
                     the file holds there"
                ),
            ));
        }
        chunk = end;
    }
    Ok(())
}

/// The little-endian u64 at byte `at`, if the source holds it.
fn u64_at<R: Read + Seek>(source: &mut R, at: u64) -> Option<u64> {
    let mut word = [0u8; 8];
    source.seek(SeekFrom::Start(at)).ok()?;
    source.read_exact(&mut word).ok()?;
    Some(u64::from_le_bytes(word))
}

/// Where a LAZ file's chunk table starts (LASzip: the i64 at the start of the point data, or
/// −1 when the last 8 bytes of the file hold it), if the file says.
fn chunk_table_offset<R: Read + Seek>(
    source: &mut R,
    point_data: u64,
    file_len: u64,
) -> Option<u64> {
    match u64_at(source, point_data)? {
        u64::MAX => u64_at(source, file_len.checked_sub(8)?),
        at => Some(at),
    }
}

/// Appends the chunk's world coordinates, scale and offset applied, as `x y z` triples.
fn append_positions(chunk: &PointData, positions: &mut Vec<f64>) {
    for ((x, y), z) in chunk.x().zip(chunk.y()).zip(chunk.z()) {
        positions.extend_from_slice(&[x, y, z]);
    }
}

fn usize_of(count: u64) -> Result<usize> {
    usize::try_from(count).map_err(|_| {
        Error::format(
            FORMAT,
            format!("{count} points do not fit this machine's memory"),
        )
    })
}

fn las_message(error: las::Error) -> String {
    match error {
        las::Error::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the file ends inside its point records (truncated)".into()
        }
        other => other.to_string(),
    }
}

fn las_error(error: las::Error) -> Error {
    match error {
        las::Error::InvalidFileSignature(_) => {
            Error::format(FORMAT, "not a LAS file (no `LASF` signature)")
        }
        other => Error::format(FORMAT, las_message(other)),
    }
}
