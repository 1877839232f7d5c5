//! What ImageData and PolyData share: the `<VTKFile>` envelope on reading, and a writer that
//! collects `DataArray` elements and the appended section.

use std::path::Path;

use rayon::prelude::*;

use super::data::{self, ByteOrder, Compressor, HeaderType, Layout, ScalarType, Source, Values};
use super::xml::{self, Document, Element};
use super::{DataArray, Encoding, VtkWriteOptions};
use crate::io::text::{excerpt, quote};
use crate::{Error, Result, Vec3};

/// Fails naming array `name` when a finite value of `values` is beyond the Float32 range.
fn check_float32(name: &str, values: impl ParallelIterator<Item = f64>) -> Result<()> {
    let beyond = |v: &f64| v.is_finite() && v.abs() > f64::from(f32::MAX);
    match values.find_first(beyond) {
        Some(v) => Err(Error::InvalidInput(format!(
            "`{name}` holds {v:e}, beyond the Float32 range (±{:e}); write Float64 instead",
            f32::MAX
        ))),
        None => Ok(()),
    }
}

/// A parsed VTK XML file with the settings its binary data needs.
pub(crate) struct VtkFile<'a> {
    pub bytes: &'a [u8],
    pub doc: Document,
    pub layout: Layout,
    pub format: &'static str,
    /// End of the base64 appended section (the `<` of `</AppendedData>`).
    appended_end: usize,
    /// Values the file's arrays may still decode, out of [`MAX_VTK_VALUES`](super::MAX_VTK_VALUES).
    budget: std::cell::Cell<usize>,
}

impl<'a> VtkFile<'a> {
    /// Parses the envelope and checks the file holds `data_type` (`ImageData`, `PolyData`).
    pub fn parse(bytes: &'a [u8], format: &'static str, data_type: &str) -> Result<Self> {
        let doc = xml::parse(bytes, format)?;
        let root = &doc.root;
        if root.name != "VTKFile" {
            return Err(Error::format(
                format,
                format!("root element is {}, not <VTKFile>", quote(&root.name)),
            ));
        }
        match root.attribute("type") {
            Some(t) if t == data_type => {}
            Some(t) => {
                return Err(Error::format(
                    format,
                    format!("file holds {}, expected {data_type}", excerpt(t)),
                ));
            }
            None => return Err(Error::format(format, "<VTKFile> has no `type`")),
        }
        let byte_order = match root.attribute("byte_order").unwrap_or("LittleEndian") {
            "LittleEndian" => ByteOrder::Little,
            "BigEndian" => ByteOrder::Big,
            other => {
                return Err(Error::format(
                    format,
                    format!("unknown byte_order {}", quote(other)),
                ));
            }
        };
        let header = match root.attribute("header_type").unwrap_or("UInt32") {
            "UInt32" => HeaderType::UInt32,
            "UInt64" => HeaderType::UInt64,
            other => {
                return Err(Error::format(
                    format,
                    format!("unknown header_type {}", quote(other)),
                ));
            }
        };
        let compressor = match root.attribute("compressor") {
            None | Some("") => Compressor::None,
            Some("vtkZLibDataCompressor") => Compressor::Zlib,
            Some("vtkLZ4DataCompressor") => Compressor::Lz4,
            Some(other) => {
                return Err(Error::Unsupported(format!(
                    "compressor {}; curvkit reads uncompressed, vtkZLibDataCompressor and \
                     vtkLZ4DataCompressor data (re-save with zlib, LZ4 or no compression)",
                    quote(other)
                )));
            }
        };
        let appended_end = match &doc.appended {
            Some(a) => memchr::memchr(b'<', &bytes[a.start..]).map_or(bytes.len(), |i| a.start + i),
            None => bytes.len(),
        };
        Ok(VtkFile {
            bytes,
            layout: Layout {
                byte_order,
                header,
                compressor,
            },
            doc,
            format,
            appended_end,
            budget: std::cell::Cell::new(super::MAX_VTK_VALUES),
        })
    }

    /// The one `<data_type>` element under `<VTKFile>`.
    pub fn dataset(&self, data_type: &str) -> Result<&Element> {
        self.doc.root.child(data_type).ok_or_else(|| {
            Error::format(
                self.format,
                format!("<VTKFile> has no <{data_type}> element"),
            )
        })
    }

    /// The `NumberOfComponents` of a `<DataArray>` (1 when absent); `what` names it in errors.
    pub fn components(&self, element: &Element, what: &str) -> Result<usize> {
        match element.attribute("NumberOfComponents") {
            None => Ok(1),
            Some(c) => match c.trim().parse::<usize>() {
                Ok(c) if c >= 1 => Ok(c),
                _ => Err(Error::format(
                    self.format,
                    format!("{what} has an invalid NumberOfComponents {}", quote(c)),
                )),
            },
        }
    }

    /// The values of a `<DataArray>`, checked to hold `tuples` tuples. Returns the array with its
    /// name and component count.
    pub fn array(&self, element: &Element, tuples: usize) -> Result<DataArray> {
        let found = self.locate(element, tuples)?;
        let (ty, count, layout) = (found.ty, found.count, self.layout);
        let (format, what) = (self.format, found.what.as_str());
        let values =
            data::decode_within(found.source, ty, count, layout, &self.budget, format, what)?;
        Ok(DataArray {
            name: found.name,
            components: found.components,
            values,
        })
    }

    /// A `<DataArray>` of `tuples` tuples whose values are decoded range by range when asked for
    /// ([`data::LazyValues`]), with its name and component count.
    pub fn lazy_array<'s>(
        &'s self,
        element: &'s Element,
        tuples: usize,
    ) -> Result<(String, usize, data::LazyValues<'s>)> {
        let found = self.locate(element, tuples)?;
        let values = data::lazy_values(
            found.source,
            found.ty,
            found.count,
            self.layout,
            self.format,
            &found.what,
        )?;
        Ok((found.name, found.components, values))
    }

    /// Where a `<DataArray>`'s values are and how they are stored.
    fn locate<'s>(&'s self, element: &'s Element, tuples: usize) -> Result<Located<'s>> {
        let format = self.format;
        let name = element.attribute("Name").unwrap_or("").to_string();
        let what = if name.is_empty() {
            "unnamed DataArray".to_string()
        } else {
            format!("DataArray {}", quote(&name))
        };
        let ty_name = element.attribute("type").ok_or_else(|| {
            Error::format_at(
                format,
                format!("{what} has no `type`"),
                element.name.as_str(),
            )
        })?;
        let ty = ScalarType::from_name(ty_name).ok_or_else(|| {
            Error::format(
                format,
                format!("{what} has unknown type {}", quote(ty_name)),
            )
        })?;
        let components = self.components(element, &what)?;
        let count = tuples
            .checked_mul(components)
            .ok_or_else(|| Error::format(format, format!("{what}: dimensions too large")))?;
        let source = match element.attribute("format").unwrap_or("ascii") {
            "ascii" => Source::Ascii(&element.text),
            "binary" => Source::Base64(element.text.as_bytes()),
            "appended" => {
                let Some(appended) = &self.doc.appended else {
                    return Err(Error::format(
                        format,
                        format!("{what} is appended but the file has no <AppendedData>"),
                    ));
                };
                let offset: usize = element
                    .attribute("offset")
                    .and_then(|o| o.trim().parse().ok())
                    .ok_or_else(|| {
                        Error::format(format, format!("{what} has no valid `offset`"))
                    })?;
                let start = appended
                    .start
                    .checked_add(offset)
                    .filter(|&s| s <= self.bytes.len());
                let Some(start) = start else {
                    return Err(Error::format(
                        format,
                        format!(
                            "truncated: {what} starts at offset {offset}, past the end of the file"
                        ),
                    ));
                };
                match appended.encoding.as_str() {
                    "raw" => Source::Raw(&self.bytes[start..]),
                    "base64" => {
                        let end = self.appended_end.max(start);
                        Source::Base64(&self.bytes[start..end])
                    }
                    other => {
                        return Err(Error::format(
                            format,
                            format!("unknown AppendedData encoding {}", quote(other)),
                        ));
                    }
                }
            }
            other => {
                return Err(Error::format(
                    format,
                    format!("{what} has unknown format {}", quote(other)),
                ));
            }
        };
        Ok(Located {
            name,
            what,
            ty,
            components,
            count,
            source,
        })
    }
}

/// A `<DataArray>` found in a file: its name (and how errors name it), type, shape and data.
struct Located<'a> {
    name: String,
    what: String,
    ty: ScalarType,
    components: usize,
    count: usize,
    source: Source<'a>,
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Builds a VTK XML file: the caller writes the element structure, [`Writer::array`] writes each
/// `DataArray` inline or into the appended section.
pub(crate) struct Writer {
    pub xml: String,
    /// The appended section's pieces (each array's header and blocks), written to the file one
    /// after the other: joining them would copy every byte once more.
    appended: Vec<Vec<u8>>,
    /// Bytes in `appended`, the offset of the next array.
    appended_len: usize,
    options: VtkWriteOptions,
}

impl Writer {
    /// Starts `<VTKFile type=data_type>`; `comment` goes in an XML comment after the prolog.
    pub fn new(data_type: &str, options: &VtkWriteOptions, comment: &str) -> Self {
        let compressor = match options.compressor().attribute() {
            Some(name) => format!(" compressor=\"{name}\""),
            None => String::new(),
        };
        let xml = format!(
            "<?xml version=\"1.0\"?>\n<!-- {} -->\n<VTKFile type=\"{data_type}\" version=\"1.0\" \
             byte_order=\"LittleEndian\" header_type=\"{}\"{compressor}>\n",
            comment.replace("--", "- -"),
            options.header_type.name()
        );
        Writer {
            xml,
            appended: Vec::new(),
            appended_len: 0,
            options: *options,
        }
    }

    /// Float values of array `name` in the precision the options ask for. A finite value beyond
    /// the Float32 range is an error naming the array, not a clamped or infinite value: clamping
    /// would need a flag in every writer's own columns and would still write a number that was
    /// never computed, while Float64, the default, holds it exactly. (Values below Float32's
    /// smallest normal lose digits or become 0, as any rounding to fewer digits does.)
    pub fn floats<'v>(&self, name: &str, values: &'v [f64]) -> Result<Values<'v>> {
        if !self.options.float32 {
            return Ok(Values::F64(values));
        }
        check_float32(name, values.par_iter().copied())?;
        Ok(Values::F32(values))
    }

    /// [`Writer::floats`] for vectors, stored as three components each.
    pub fn vectors<'v>(&self, name: &str, values: &'v [Vec3]) -> Result<Values<'v>> {
        if !self.options.float32 {
            return Ok(Values::Vectors(values));
        }
        check_float32(name, values.par_iter().flat_map_iter(|v| [v.x, v.y, v.z]))?;
        Ok(Values::Vectors32(values))
    }

    /// Writes one `<DataArray>` (or `<Array>` for field data, via `tag`) at `indent`.
    pub fn array(
        &mut self,
        tag: &str,
        indent: usize,
        name: &str,
        components: usize,
        values: &Values<'_>,
        extra_attributes: &str,
    ) -> Result<()> {
        let pad = " ".repeat(indent);
        let mut attrs = format!(
            "type=\"{}\" Name=\"{}\"",
            values.scalar_type().name(),
            super::xml::escape(name)
        );
        if components != 1 {
            attrs.push_str(&format!(" NumberOfComponents=\"{components}\""));
        }
        attrs.push_str(extra_attributes);
        if components == 1 {
            if let Some((lo, hi)) = values.range() {
                attrs.push_str(&format!(" RangeMin=\"{lo}\" RangeMax=\"{hi}\""));
            }
        }
        let compressor = self.options.compressor();
        let header = self.options.header_type;
        match self.options.encoding {
            Encoding::Appended => {
                let encoded = data::encode_binary(values, header, compressor)?;
                self.xml.push_str(&format!(
                    "{pad}<{tag} {attrs} format=\"appended\" offset=\"{}\"/>\n",
                    self.appended_len
                ));
                self.appended_len += encoded.len();
                self.appended.push(encoded.header);
                self.appended.extend(encoded.blocks);
            }
            Encoding::Base64 | Encoding::Ascii => {
                let (format, binary) = if self.options.encoding == Encoding::Ascii {
                    ("ascii", None)
                } else {
                    ("binary", Some((header, compressor)))
                };
                let text = data::inline_text(values, binary)?;
                self.xml.push_str(&format!(
                    "{pad}<{tag} {attrs} format=\"{format}\">\n{pad}  {}\n{pad}</{tag}>\n",
                    text.replace('\n', &format!("\n{pad}  "))
                ));
            }
        }
        Ok(())
    }

    /// Closes the file and writes it to `path` through a temporary file renamed into place,
    /// streaming the XML and the appended data without joining them in memory.
    pub fn finish(self, path: &Path) -> Result<()> {
        crate::io::atomic::write_streaming(path, |file| self.write_to(file))
    }

    /// Closes the file and returns its bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.xml.len() + self.appended_len + 64);
        // writing to a Vec cannot fail
        let _ = self.write_to(&mut bytes);
        bytes
    }

    /// Closes the file into `out`: the XML, then the appended section if there is one.
    fn write_to(mut self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        if self.appended.is_empty() && self.options.encoding != Encoding::Appended {
            self.xml.push_str("</VTKFile>\n");
            out.write_all(self.xml.as_bytes())
        } else {
            self.xml.push_str("  <AppendedData encoding=\"raw\">\n   _");
            out.write_all(self.xml.as_bytes())?;
            for piece in &self.appended {
                out.write_all(piece)?;
            }
            out.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
        }
    }
}
