//! Reading the files a scene is made of (the scene file and its `Glsl`
//! files) without trusting them: only regular files (a FIFO would block,
//! `/dev/zero` would never end), at most a set size, UTF-8 (an optional
//! byte-order mark is accepted), and, for GLSL, ASCII without NUL bytes.
//! What is wrong is said about the file, with the line and column where
//! there is one.

use std::io::Read as _;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::Path;

pub use marcher_interface::limits::{MAX_GLSL_BYTES, MAX_SCENE_BYTES};

/// Why a file could not be used, and where in it (line and column from 1;
/// 0 where the problem is the whole file).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceError {
    pub line: usize,
    pub col: usize,
    pub message: String,
}

impl SourceError {
    fn whole(message: String) -> Self {
        Self {
            line: 0,
            col: 0,
            message,
        }
    }
}

/// A name or piece of text as an error message shows it: control
/// characters escaped (a newline cannot break the message into lines) and
/// cut to a readable length.
pub fn shown(text: &str) -> String {
    const MAX: usize = 48;
    let escaped: String = text.chars().flat_map(char::escape_debug).collect();
    // Quotes stay as they are; only what would break the line is escaped.
    let escaped = escaped.replace("\\\"", "\"").replace("\\'", "'");
    if escaped.chars().count() <= MAX {
        escaped
    } else {
        cut(&escaped, MAX, text.chars().count())
    }
}

/// The first `keep` characters of `text`, and how long the whole was
/// (`of` characters): how every long echoed name or path is cut.
pub fn cut(text: &str, keep: usize, of: usize) -> String {
    let head: String = text.chars().take(keep).collect();
    format!("{head}... ({of} characters)")
}

/// The line and column (from 1, in characters) of a byte offset: the
/// one place a position in a file is counted.
pub fn line_col(bytes: &[u8], offset: usize) -> (usize, usize) {
    LineCursor::new(bytes).line_col(offset)
}

/// Lines and columns of offsets asked for in increasing order, each
/// counted on from the last: a scan that asks for every node of a file
/// pays for the file's length once, not once a node.
pub struct LineCursor<'a> {
    bytes: &'a [u8],
    at: usize,
    line: usize,
    col: usize,
}

impl<'a> LineCursor<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            at: 0,
            line: 1,
            col: 1,
        }
    }

    /// The line and column of `offset` (counted again from the start when
    /// it is before the last one asked for).
    pub fn line_col(&mut self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.bytes.len());
        if offset < self.at {
            *self = Self::new(self.bytes);
        }
        for &b in &self.bytes[self.at..offset] {
            if b == b'\n' {
                self.line += 1;
                self.col = 1;
            } else if b & 0xC0 != 0x80 {
                // A character starts at each byte that is not a UTF-8
                // continuation byte.
                self.col += 1;
            }
        }
        self.at = offset;
        (self.line, self.col)
    }
}

/// Reads a text file of at most `limit` bytes; `what` says what it is for
/// the messages ("scene file", "Glsl file").
pub fn read_text(path: &Path, what: &str, limit: u64) -> Result<String, SourceError> {
    let describe = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => format!("there is no {what} here"),
        std::io::ErrorKind::PermissionDenied => {
            format!("the {what} cannot be read (permission denied)")
        }
        _ => format!("cannot read the {what}: {e}"),
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        // Opening a FIFO that slipped past the check does not wait for a
        // writer (O_NONBLOCK has no effect on regular files).
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| SourceError::whole(describe(e)))?;
    let meta = file
        .metadata()
        .map_err(|e| SourceError::whole(describe(e)))?;
    if meta.is_dir() {
        return Err(SourceError::whole(format!(
            "this is a folder, not a {what}"
        )));
    }
    if !meta.is_file() {
        return Err(SourceError::whole(format!(
            "not a regular file (a FIFO, socket or device); a {what} must be a regular file"
        )));
    }
    let too_big = |n: u64| {
        SourceError::whole(format!(
            "the {what} is {n} bytes or more; the limit is {limit} bytes"
        ))
    };
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| SourceError::whole(describe(e)))?;
    if bytes.len() as u64 > limit {
        return Err(too_big(bytes.len() as u64));
    }
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    match std::str::from_utf8(body) {
        Ok(text) => Ok(text.to_string()),
        Err(e) => {
            let at = e.valid_up_to();
            let (line, col) = line_col(body, at);
            Err(SourceError {
                line,
                col,
                message: format!(
                    "the {what} is not UTF-8 text: the byte 0x{:02x} at byte offset {at} is not \
                     valid UTF-8",
                    body[at]
                ),
            })
        }
    }
}

/// GLSL is ASCII: the first character that is not (a NUL byte, a
/// non-ASCII letter), located, or `None`.
pub fn non_ascii(text: &str) -> Option<SourceError> {
    let (at, c) = text.char_indices().find(|&(_, c)| {
        !c.is_ascii() || c == '\0' || (c.is_ascii_control() && !"\n\r\t\x0c\x0b".contains(c))
    })?;
    let (line, col) = line_col(text.as_bytes(), at);
    let what = if c == '\0' {
        "a NUL byte".to_string()
    } else {
        format!("`{}`", shown(&c.to_string()))
    };
    Some(SourceError {
        line,
        col,
        message: format!("GLSL is ASCII text; found {what}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines and columns in characters, asked for forwards, backwards and
    /// at the end, through one cursor as through fresh counts.
    #[test]
    fn the_cursor_counts_lines_and_characters() {
        let text = "ab\nçé x\n\n  Z(".as_bytes();
        let mut cursor = LineCursor::new(text);
        assert_eq!(cursor.line_col(0), (1, 1));
        assert_eq!(cursor.line_col(2), (1, 3));
        assert_eq!(cursor.line_col(3), (2, 1));
        // After `çé ` (five bytes, three characters).
        assert_eq!(cursor.line_col(8), (2, 4));
        assert_eq!(cursor.line_col(1), (1, 2));
        assert_eq!(cursor.line_col(text.len() - 2), (4, 3));
        assert_eq!(cursor.line_col(usize::MAX), (4, 5));
        assert_eq!(line_col(text, 8), (2, 4));
    }

    fn file_with(bytes: &[u8]) -> tempfile::NamedTempFile {
        let f = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(f.path(), bytes).unwrap();
        f
    }

    #[test]
    fn a_byte_order_mark_is_accepted() {
        let f = file_with(b"\xEF\xBB\xBFScene(root: Sphere(radius: 1))");
        assert_eq!(
            read_text(f.path(), "scene file", 100).unwrap(),
            "Scene(root: Sphere(radius: 1))"
        );
    }

    #[test]
    fn broken_utf8_is_located() {
        let f = file_with(b"Scene(\n  root: \xff)");
        let e = read_text(f.path(), "scene file", 100).unwrap_err();
        assert_eq!((e.line, e.col), (2, 9), "{e:?}");
        assert!(e.message.contains("0xff at byte offset 15"), "{e:?}");
    }

    #[test]
    fn folders_special_files_and_big_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_text(dir.path(), "scene file", 100).unwrap_err();
        assert!(e.message.contains("folder"), "{e:?}");
        let e = read_text(Path::new("/dev/zero"), "scene file", 100).unwrap_err();
        assert!(e.message.contains("not a regular file"), "{e:?}");
        let e = read_text(&dir.path().join("nope.ron"), "scene file", 100).unwrap_err();
        assert!(e.message.contains("no scene file"), "{e:?}");
        let f = file_with(&[b'a'; 101]);
        let e = read_text(f.path(), "scene file", 100).unwrap_err();
        assert!(e.message.contains("limit is 100 bytes"), "{e:?}");
    }

    #[test]
    fn shown_text_stays_on_one_short_line() {
        assert_eq!(shown("red"), "red");
        assert_eq!(shown("a\nb"), "a\\nb");
        let long = "x".repeat(1_000_000);
        let s = shown(&long);
        assert!(s.len() < 100 && s.contains("1000000 characters"), "{s}");
    }

    #[test]
    fn glsl_must_be_ascii() {
        assert!(non_ascii("float sdf(vec3 p) { return 1.0; }\n").is_none());
        let e = non_ascii("float a;\n// é\n").unwrap();
        assert_eq!((e.line, e.col), (2, 4));
        let e = non_ascii("x\0").unwrap();
        assert!(e.message.contains("NUL"), "{e:?}");
    }
}
