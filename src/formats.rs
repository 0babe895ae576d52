//! The file formats the experiments write, on `serde`: versioned JSON Lines record files,
//! pretty-printed `results.json` files and CSV tables.
//!
//! - Record files ([`write_json_lines`], [`read_json_lines`]) are JSON Lines: a header
//!   object on the first line naming the format and its version, then one JSON object per
//!   line, each with a `"kind"`. The header counts the lines that follow, so a file cut
//!   at a line boundary is told from a complete one. Floats are written by `serde_json`
//!   in the shortest form that reads back to the same `f64` (and read back exactly, with
//!   its `float_roundtrip` feature); a non-finite float would be written as `null` by
//!   JSON, so record fields that may hold one use [`Real`], which spells NaN and ±∞ out.
//! - [`to_json_pretty`] prints a results document with two-space indentation and the
//!   number format of the hand printer it replaced (see [`RustFloats`]); non-finite
//!   numbers print as `null`.
//! - [`write_csv`] writes RFC 4180 CSV with the `csv` crate: CRLF line ends, fields
//!   quoted only when needed.
//!
//! # References
//! - JSON Lines, <https://jsonlines.org/> (UTF-8, one JSON value per `\n`-ended line).
//! - T. Bray, ed. (2017), RFC 8259, "The JavaScript Object Notation (JSON) Data
//!   Interchange Format", sections 6 and 7.
//! - Y. Shafranovich (2005), RFC 4180, "Common Format and MIME Type for Comma-Separated
//!   Values (CSV) Files", section 2.

use crate::trials::ShardSetError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::io::{self, Write};
use std::path::Path;

/// Why a record file could not be read or merged.
#[derive(Debug)]
pub enum RecordsError {
    /// The text is empty.
    Empty,
    /// The first line is not a header of the expected format; `found` is what it holds
    /// (a v1 text header, another format's name, or a JSON error).
    NotThisFormat {
        /// The expected `"format"` value.
        expected: &'static str,
        /// A description of the first line.
        found: String,
    },
    /// The header names the right format with a version this reader does not read.
    Version {
        /// The version this reader reads.
        expected: u32,
        /// The version in the file.
        found: u64,
    },
    /// A line (1-based) is not valid JSON of the expected shape.
    Json {
        /// The 1-based line number.
        line: usize,
        /// What `serde_json` reported.
        source: serde_json::Error,
    },
    /// A line (1-based) is well-formed JSON with a wrong or unknown `"kind"`, or values
    /// that do not fit together.
    Invalid {
        /// The 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file has fewer record lines than its header announces, or does not end with a
    /// line feed: it was cut short.
    Truncated {
        /// Record lines the header announces.
        expected: usize,
        /// Complete record lines present.
        found: usize,
    },
    /// The file has more lines than its header announces.
    Trailing {
        /// The 1-based number of the first extra line.
        line: usize,
    },
    /// Record files that are not the complete set of shards of one experiment.
    Shards(ShardSetError),
}

impl fmt::Display for RecordsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "the record file is empty"),
            Self::NotThisFormat { expected, found } => {
                write!(f, "line 1: not a {expected} file: {found}")
            }
            Self::Version { expected, found } => write!(
                f,
                "line 1: record format version {found}, this build reads version {expected}"
            ),
            Self::Json { line, source } => write!(f, "line {line}: {source}"),
            Self::Invalid { line, message } => write!(f, "line {line}: {message}"),
            Self::Truncated { expected, found } => write!(
                f,
                "the header announces {expected} record lines, {found} are complete (truncated?)"
            ),
            Self::Trailing { line } => {
                write!(f, "line {line}: more lines than the header announces")
            }
            Self::Shards(e) => e.fmt(f),
        }
    }
}

impl From<ShardSetError> for RecordsError {
    fn from(e: ShardSetError) -> Self {
        Self::Shards(e)
    }
}

impl std::error::Error for RecordsError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Json { source, .. } => Some(source),
            Self::Shards(e) => Some(e),
            _ => None,
        }
    }
}

/// An `f64` in a record file: a JSON number when finite, else the string `"NaN"`,
/// `"inf"` or `"-inf"`, so that no value changes on the way through a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Real(pub f64);

impl Serialize for Real {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let x = self.0;
        if x.is_finite() {
            s.serialize_f64(x)
        } else if x.is_nan() {
            s.serialize_str("NaN")
        } else if x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Number(f64),
            Word(String),
        }
        match Repr::deserialize(d)? {
            Repr::Number(x) => Ok(Self(x)),
            Repr::Word(w) => match w.as_str() {
                "NaN" => Ok(Self(f64::NAN)),
                "inf" => Ok(Self(f64::INFINITY)),
                "-inf" => Ok(Self(f64::NEG_INFINITY)),
                _ => Err(serde::de::Error::custom(format!(
                    "expected a number, \"NaN\", \"inf\" or \"-inf\", found {w:?}"
                ))),
            },
        }
    }
}

/// `#[serde(with = "crate::formats::real")]` for an `f64` field written as a [`Real`].
pub mod real {
    use super::Real;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Serialises `x` as [`Real`] does.
    ///
    /// # Errors
    /// The serialiser's.
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        Real(*x).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Neither a number nor `"NaN"`, `"inf"` or `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Real::deserialize(d).map(|r| r.0)
    }
}

/// The first two fields of every record file's header line.
#[derive(Debug, Deserialize)]
struct FormatTag {
    format: String,
    version: u64,
}

/// Writes a record file: `header` (serialised with `"format"`, `"version"` and
/// `"lines"` in front) and then each of `lines`, one JSON object per `\n`-ended line.
pub fn write_json_lines<H: Serialize, L: Serialize>(
    format: &str,
    version: u32,
    header: &H,
    lines: &[L],
) -> String {
    #[derive(Serialize)]
    struct Head<'a, H> {
        format: &'a str,
        version: u32,
        lines: usize,
        #[serde(flatten)]
        settings: &'a H,
    }
    let head = Head {
        format,
        version,
        lines: lines.len(),
        settings: header,
    };
    let mut out = to_line(&head);
    for line in lines {
        out.push_str(&to_line(line));
    }
    out
}

/// One JSON object and a line feed. Serialising the record types of this crate cannot
/// fail: they hold strings, integers, finite `f64`s and [`Real`]s only.
fn to_line<T: Serialize>(value: &T) -> String {
    let mut line = serde_json::to_string(value).expect("record lines serialise");
    line.push('\n');
    line
}

/// Reads and parses every record file in `paths` (the shards a `--merge` names), in order.
///
/// # Errors
/// The first file that cannot be read or parsed, as `"PATH: reason"`.
pub fn read_record_files<T>(
    paths: &[std::path::PathBuf],
    parse: impl Fn(&str) -> Result<T, RecordsError>,
) -> Result<Vec<T>, String> {
    paths
        .iter()
        .map(|f| {
            std::fs::read_to_string(f)
                .map_err(|e| e.to_string())
                .and_then(|t| parse(&t).map_err(|e| e.to_string()))
                .map_err(|e| format!("{}: {e}", f.display()))
        })
        .collect()
}

/// Reads a record file written by [`write_json_lines`]: checks the header's `"format"`
/// and `"version"`, parses the header as `H` and every further line as `L` (with its
/// 1-based line number), and checks the line count.
///
/// # Errors
/// A [`RecordsError`] for an empty file, a wrong format or version, a line that does not
/// parse, or a line count that differs from the header's.
pub fn read_json_lines<H: DeserializeOwned, L: DeserializeOwned>(
    text: &str,
    format: &'static str,
    version: u32,
) -> Result<(H, Vec<(usize, L)>), RecordsError> {
    let mut lines = text.split_terminator('\n');
    let first = lines.next().ok_or(RecordsError::Empty)?;
    let tag: FormatTag = serde_json::from_str(first).map_err(|e| RecordsError::NotThisFormat {
        expected: format,
        found: if e.is_eof() {
            "the header line is cut short (truncated?)".into()
        } else if first.starts_with('{') {
            e.to_string()
        } else {
            format!(
                "it starts with {:?} (examples/convert_records.rs converts version 1 \
                 text record files)",
                first.chars().take(40).collect::<String>()
            )
        },
    })?;
    if tag.format != format {
        return Err(RecordsError::NotThisFormat {
            expected: format,
            found: format!("its format is {:?}", tag.format),
        });
    }
    if tag.version != u64::from(version) {
        return Err(RecordsError::Version {
            expected: version,
            found: tag.version,
        });
    }
    #[derive(Deserialize)]
    struct Head<H> {
        lines: usize,
        #[serde(flatten)]
        settings: H,
    }
    let head: Head<H> =
        serde_json::from_str(first).map_err(|source| RecordsError::Json { line: 1, source })?;
    let mut records = Vec::with_capacity(head.lines);
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        if records.len() == head.lines {
            return Err(RecordsError::Trailing { line: n });
        }
        let record = serde_json::from_str(line).map_err(|source| {
            if source.is_eof() {
                RecordsError::Truncated {
                    expected: head.lines,
                    found: records.len(),
                }
            } else {
                RecordsError::Json { line: n, source }
            }
        })?;
        records.push((n, record));
    }
    if records.len() < head.lines || !text.ends_with('\n') {
        return Err(RecordsError::Truncated {
            expected: head.lines,
            found: records
                .len()
                .saturating_sub(usize::from(!text.ends_with('\n'))),
        });
    }
    Ok((head.settings, records))
}

/// A [`serde_json::ser::Formatter`] that prints like [`serde_json::ser::PrettyFormatter`]
/// (two spaces per level, `": "` after keys, `[]` and `{}` when empty) but writes each
/// `f64` as Rust's `Display` does — the shortest decimal that reads back to the same
/// `f64`, integers without `.0` — switching to Rust's `LowerExp` (`1.5e-7`, `1e16`) below
/// 1e-5 and from 1e16 in magnitude. These are the digits of the hand printer the results
/// files were first written with, so they stay byte for byte the same; `serde_json`'s own
/// float format differs only by a `.0` after integral values.
#[derive(Debug)]
pub struct RustFloats<'a>(serde_json::ser::PrettyFormatter<'a>);

impl Default for RustFloats<'_> {
    fn default() -> Self {
        Self(serde_json::ser::PrettyFormatter::with_indent(b"  "))
    }
}

impl serde_json::ser::Formatter for RustFloats<'_> {
    fn write_f64<W: ?Sized + Write>(&mut self, w: &mut W, x: f64) -> io::Result<()> {
        if x != 0.0 && (x.abs() < 1e-5 || x.abs() >= 1e16) {
            write!(w, "{x:e}")
        } else {
            write!(w, "{x}")
        }
    }
    fn begin_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.begin_array(w)
    }
    fn end_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.end_array(w)
    }
    fn begin_array_value<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.0.begin_array_value(w, first)
    }
    fn end_array_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.end_array_value(w)
    }
    fn begin_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.begin_object(w)
    }
    fn end_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.end_object(w)
    }
    fn begin_object_key<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.0.begin_object_key(w, first)
    }
    fn begin_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.begin_object_value(w)
    }
    fn end_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.0.end_object_value(w)
    }
}

/// `value` as pretty-printed JSON with [`RustFloats`], without a trailing newline.
/// Non-finite `f64`s print as `null`.
///
/// # Errors
/// The error of `value`'s `Serialize` implementation (a map with non-string keys, a
/// custom error); the derived implementations of this crate's results have none.
pub fn to_json_pretty<T: Serialize + ?Sized>(value: &T) -> serde_json::Result<String> {
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, RustFloats::default());
    value.serialize(&mut ser)?;
    Ok(String::from_utf8(out).expect("serde_json writes UTF-8"))
}

/// An object whose members keep the given order (a `serde_json::Map` would sort them).
#[derive(Debug)]
pub struct Ordered<K, V>(pub Vec<(K, V)>);

impl<K: Serialize, V: Serialize> Serialize for Ordered<K, V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

/// Writes `header` and then `rows` to `path` as RFC 4180 CSV with the `csv` crate: fields
/// separated by commas, quoted only when they contain a comma, a double quote, a CR or a
/// LF (inner quotes doubled), each record ended by CRLF. The file is created or
/// truncated. An empty `header` writes no header line.
///
/// # Errors
/// An [`io::ErrorKind::InvalidInput`] error, before the file is touched, when a row has a
/// different number of fields than a non-empty `header`; otherwise any error from creating
/// or writing the file.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<String>]) -> io::Result<()> {
    if !header.is_empty()
        && let Some((i, row)) = rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != header.len())
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "CSV row {i} has {} fields but the header has {}",
                row.len(),
                header.len()
            ),
        ));
    }
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::CRLF)
        .flexible(header.is_empty())
        .from_path(path)?;
    if !header.is_empty() {
        out.write_record(header)?;
    }
    for row in rows {
        out.write_record(row)?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip_bit_for_bit_including_non_finite() {
        let values = [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            2.225_073_858_507_201e-308,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            0.1 + 0.2,
            1e-7,
            1e16,
            123_456_789.012_345_68,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let text = serde_json::to_string(&values.map(Real)).unwrap();
        let back: Vec<Real> = serde_json::from_str(&text).unwrap();
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.0.to_bits(), "{a:e} came back as {:e}", b.0);
        }
        assert!(text.contains("\"NaN\",\"inf\",\"-inf\""), "{text}");
        assert!(text.starts_with("[0.0,-0.0,5e-324,"), "{text}");
        assert!(serde_json::from_str::<Real>("\"nan\"").is_err());
        assert!(serde_json::from_str::<Real>("null").is_err());
    }

    #[test]
    fn reals_round_trip_for_random_bit_patterns() {
        // xorshift64: every exponent and mantissa shape, subnormals included.
        let mut s = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = f64::from_bits(s);
            let text = serde_json::to_string(&Real(x)).unwrap();
            let back: Real = serde_json::from_str(&text).unwrap();
            assert!(
                back.0.to_bits() == x.to_bits() || (x.is_nan() && back.0.is_nan()),
                "{text}"
            );
        }
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Head {
        seed: u64,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
    enum Line {
        Point { x: Real },
    }

    #[test]
    fn json_lines_header_count_and_errors() {
        let lines = [Line::Point { x: Real(1.5) }, Line::Point { x: Real(-0.0) }];
        let text = write_json_lines("t/x", 2, &Head { seed: u64::MAX }, &lines);
        assert_eq!(
            text,
            "{\"format\":\"t/x\",\"version\":2,\"lines\":2,\"seed\":18446744073709551615}\n\
             {\"kind\":\"point\",\"x\":1.5}\n{\"kind\":\"point\",\"x\":-0.0}\n"
        );
        let read = |t: &str| read_json_lines::<Head, Line>(t, "t/x", 2);
        let (head, back) = read(&text).unwrap();
        assert_eq!(head.seed, u64::MAX);
        assert_eq!(back.iter().map(|(n, _)| *n).collect::<Vec<_>>(), [2, 3]);
        assert_eq!(back[1].1, lines[1]);
        let err = |t: &str| read(t).unwrap_err().to_string();
        assert!(matches!(read(""), Err(RecordsError::Empty)));
        assert!(err("# td-transfer mc_transfer records v1\n").contains("not a t/x file"));
        assert!(err(&text.replace("t/x", "t/y")).contains("\"t/y\""));
        assert!(matches!(
            read(&text.replace("\"version\":2", "\"version\":3")),
            Err(RecordsError::Version { found: 3, .. })
        ));
        let e = err(&text.replace("1.5", "1.5,\"y\":1"));
        assert!(e.starts_with("line 2: unknown field `y`"), "{e}");
        let e = err(&text.replace("point", "curve"));
        assert!(e.starts_with("line 2: unknown variant `curve`"), "{e}");
        let e = err(&text.replace("-0.0", "\"x\""));
        assert!(e.starts_with("line 3:"), "{e}");
        // Cut inside a line, at a line boundary, or before the last line feed.
        for cut in [
            text.len() - 5,
            text.find("\n{\"kind").unwrap() + 1,
            text.len() - 1,
        ] {
            assert!(
                matches!(read(&text[..cut]), Err(RecordsError::Truncated { .. })),
                "cut at {cut}: {:?}",
                read(&text[..cut])
            );
        }
        let e = err(&format!("{text}{{\"kind\":\"point\",\"x\":1}}\n"));
        assert!(e.starts_with("line 4: more lines"), "{e}");
        assert!(err(&text[..20]).contains("cut short"));
    }

    #[derive(Serialize)]
    struct Sample {
        name: &'static str,
        counts: Vec<usize>,
        empty: Vec<f64>,
        values: Ordered<&'static str, f64>,
        none: Option<[f64; 2]>,
    }

    #[test]
    fn pretty_results_keep_the_hand_printers_layout_and_digits() {
        let sample = Sample {
            name: "a \"q\"\n\u{1}",
            counts: vec![25, 0],
            empty: Vec::new(),
            values: Ordered(vec![
                ("z", 2.0),
                ("a", -0.0),
                ("small", 1.5e-7),
                ("edge", 1e-5),
                ("big", 1e16),
                ("below_big", 9_999_999_999_999_998.0),
                ("nan", f64::NAN),
                ("inf", f64::NEG_INFINITY),
                ("third", 1.0 / 3.0),
            ]),
            none: None,
        };
        let text = to_json_pretty(&sample).unwrap();
        assert_eq!(
            text,
            r#"{
  "name": "a \"q\"\n\u0001",
  "counts": [
    25,
    0
  ],
  "empty": [],
  "values": {
    "z": 2,
    "a": -0,
    "small": 1.5e-7,
    "edge": 0.00001,
    "big": 1e16,
    "below_big": 9999999999999998,
    "nan": null,
    "inf": null,
    "third": 0.3333333333333333
  },
  "none": null
}"#
        );
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["values"]["third"].as_f64(), Some(1.0 / 3.0));
        assert_eq!(back["values"]["small"].as_f64(), Some(1.5e-7));
    }

    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("td-formats-{}-{name}", std::process::id()))
    }

    #[test]
    fn csv_is_rfc_4180_with_crlf_and_minimal_quoting() {
        let path = temp("quoting.csv");
        let rows = vec![
            vec!["plain".to_string(), " spaced ".into(), "a,b".into()],
            vec!["say \"hi\"".into(), "two\nlines".into(), "cr\r".into()],
            vec![String::new(), "-".into(), "1.5e-7".into()],
        ];
        write_csv(&path, &["x", "y", "z"], &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "x,y,z\r\nplain, spaced ,\"a,b\"\r\n\"say \"\"hi\"\"\",\"two\nlines\",\"cr\r\"\r\n,-,1.5e-7\r\n"
        );
        let ragged = write_csv(&path, &["x", "y"], &rows).unwrap_err();
        assert_eq!(ragged.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            text,
            "file untouched"
        );
        write_csv(
            &path,
            &["run", "agent"],
            &[vec!["0".into(), "Sarsa(λ), α=0.1".into()]],
        )
        .unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "run,agent\r\n0,\"Sarsa(λ), α=0.1\"\r\n"
        );
        write_csv(
            &path,
            &[],
            &[vec!["1".into()], vec!["2".into(), "3".into()]],
        )
        .unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "1\r\n2,3\r\n");
        write_csv(&path, &[], &[]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "");
        std::fs::remove_file(&path).unwrap();
    }
}
