//! The file header, the metadata maps and the grid descriptors of a `.vdb` file, as
//! `openvdb/io/Archive.cc` (`Archive::readHeader`), `openvdb/io/File.cc`
//! (`File::readGridDescriptors`), `openvdb/io/GridDescriptor.cc` (`GridDescriptor::read`) and
//! `openvdb/Metadata.h`/`MetaMap.cc` (`MetaMap::readMeta`) of OpenVDB 10 read them.

use super::cursor::Cursor;
use crate::{Error, Result};

/// OpenVDB's magic number, `0x56444220` (" BDV") as a little-endian 64-bit integer.
const MAGIC: [u8; 8] = [0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0];

/// The oldest file version read: 222 (`OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION`), the first
/// that stores the compression per grid and a per-node compression flag.
pub(super) const OLDEST_VERSION: u32 = 222;
/// The newest file version read: 224 (`OPENVDB_FILE_VERSION_MULTIPASS_IO`), what OpenVDB 10
/// writes.
pub(super) const NEWEST_VERSION: u32 = 224;

/// The suffix OpenVDB appends to a grid's type name when its floats are stored as half floats
/// (`HALF_FLOAT_TYPENAME_SUFFIX` in `openvdb/io/GridDescriptor.cc`).
const HALF_FLOAT_SUFFIX: &str = "_HalfFloat";

/// The separator between a grid's name and the suffix that makes duplicate names unique
/// (`GridDescriptor::addSuffix`: ASCII record separator).
const NAME_SUFFIX_SEPARATOR: char = '\u{1e}';

/// What the file header says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Header {
    /// The file format version (224 for OpenVDB 10).
    pub version: u32,
    /// Major and minor version of the library that wrote the file.
    pub library: (u32, u32),
}

/// Reads the header: magic, versions, the grid-offsets flag and the UUID.
pub(super) fn read_header(c: &mut Cursor<'_>) -> Result<Header> {
    if c.take(8, "magic number").ok() != Some(&MAGIC[..]) {
        return Err(Error::format(
            super::cursor::FORMAT,
            "not an OpenVDB file: it does not start with the magic number 0x56444220",
        ));
    }
    let version = c.u32("file version")?;
    if !(OLDEST_VERSION..=NEWEST_VERSION).contains(&version) {
        return Err(Error::Unsupported(format!(
            "OpenVDB file format version {version}; curvkit reads versions {OLDEST_VERSION} to \
             {NEWEST_VERSION} (OpenVDB 10 writes {NEWEST_VERSION})"
        )));
    }
    let library = (c.u32("library version")?, c.u32("library version")?);
    if c.u8("grid offsets flag")? == 0 {
        return Err(Error::Unsupported(
            "an OpenVDB stream without grid offsets (written by io::Stream); curvkit reads \
             files written by io::File, as pyopenvdb.write and vdb_tool write them"
                .into(),
        ));
    }
    // the UUID, 36 ASCII characters (version ≥ 218)
    c.take(36, "file UUID")?;
    Ok(Header { version, library })
}

/// One entry of a metadata map: its name, type name and serialized value.
pub(super) struct MetaEntry<'a> {
    pub name: String,
    pub type_name: String,
    pub value: &'a [u8],
}

/// Reads a metadata map (`MetaMap::readMeta`): a u32 count, then per entry its name, its type
/// name and its value as a u32 byte count and the bytes, so that entries of any type are kept
/// or skipped alike.
pub(super) fn read_metadata<'a>(c: &mut Cursor<'a>) -> Result<Vec<MetaEntry<'a>>> {
    let count = c.u32("metadata count")? as usize;
    // name length, type length and value length, four bytes each
    c.room(count, 12, "metadata entries")?;
    let mut entries = Vec::with_capacity(count);
    for _ in 0..count {
        let name = c.string("metadata name")?;
        let type_name = c.string("metadata type")?;
        let len = c.u32("metadata value")? as usize;
        let value = c.take(len, "metadata value")?;
        entries.push(MetaEntry {
            name,
            type_name,
            value,
        });
    }
    Ok(entries)
}

/// The value of string metadata `name`, if the map holds one.
pub(super) fn string_metadata(entries: &[MetaEntry<'_>], name: &str) -> Option<String> {
    entries
        .iter()
        .find(|e| e.name == name && e.type_name == "string")
        .map(|e| String::from_utf8_lossy(e.value).into_owned())
}

/// A grid descriptor: the grid's name and type and where its data lies.
#[derive(Debug, Clone)]
pub(super) struct Descriptor {
    /// The grid's name, without the suffix that makes duplicates unique.
    pub name: String,
    /// The tree type without the half-float suffix, as `Tree_float_5_4_3`.
    pub grid_type: String,
    /// Whether the values are stored as 16-bit half floats.
    pub half_float: bool,
    /// The grid whose tree this one shares, for an instance; empty otherwise.
    pub instance_of: String,
    /// Offset of the grid's compression flags, metadata, transform and tree.
    pub grid_pos: i64,
    /// Offset of the next descriptor.
    pub end_pos: i64,
}

/// Reads a grid descriptor (`GridDescriptor::read`): unique name, type name, the instance
/// parent's name, then the offsets of the grid, of its leaf buffers and of its end.
pub(super) fn read_descriptor(c: &mut Cursor<'_>) -> Result<Descriptor> {
    let unique = c.string("grid name")?;
    let name = match unique.split_once(NAME_SUFFIX_SEPARATOR) {
        Some((name, _)) => name.to_string(),
        None => unique,
    };
    let stored_type = c.string("grid type")?;
    let (grid_type, half_float) = match stored_type.strip_suffix(HALF_FLOAT_SUFFIX) {
        Some(t) => (t.to_string(), true),
        None => (stored_type, false),
    };
    let instance_of = c.string("instance parent")?;
    let grid_pos = c.i64("grid offset")?;
    // the offset of the leaf buffers, which follow the topology anyway
    c.take(8, "buffer offset")?;
    let end_pos = c.i64("grid end offset")?;
    Ok(Descriptor {
        name,
        grid_type,
        half_float,
        instance_of,
        grid_pos,
        end_pos,
    })
}
