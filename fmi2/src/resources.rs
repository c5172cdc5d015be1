//! Decoding the `fmuResourceLocation` URI that importers pass to fmi2Instantiate.

use std::path::PathBuf;

/// How local paths are spelled on the platform the FMU runs on. The decoding is the
/// same everywhere except for drive letters, and both spellings are tested on every
/// platform, so the Windows rules are checked by the Linux test run too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathStyle {
    /// `/abs/path`.
    Unix,
    /// `C:/abs/path`: the URI's `/C:/…` loses its leading slash (RFC 8089, appendix E.2).
    Windows,
}

impl PathStyle {
    /// The style of the platform this binary was built for.
    pub const NATIVE: PathStyle = if cfg!(windows) { PathStyle::Windows } else { PathStyle::Unix };
}

/// The local directory named by a `file:` URI, in the spellings importers use:
/// `file:///abs/path`, `file:/abs/path`, `file://localhost/abs/path`, with
/// percent-encoded bytes decoded; on Windows also `file:///C:/abs/path`, which gives
/// `C:/abs/path`. Anything else (another scheme, a remote host, a malformed escape)
/// gives `None`.
pub fn resource_dir(uri: &str) -> Option<PathBuf> {
    resource_dir_in(uri, PathStyle::NATIVE)
}

/// [`resource_dir`] for the path spelling `style`.
pub fn resource_dir_in(uri: &str, style: PathStyle) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // An authority follows: only an empty one or `localhost` is local.
        let slash = after.find('/')?;
        let (host, path) = after.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return None;
    }
    let decoded = percent_decode(path)?;
    match style {
        PathStyle::Windows if starts_with_drive(&decoded[1..]) => Some(PathBuf::from(&decoded[1..])),
        _ => Some(PathBuf::from(decoded)),
    }
}

/// `C:` alone or followed by a separator: a drive letter, not a folder called `C:`.
fn starts_with_drive(path: &str) -> bool {
    match path.as_bytes() {
        [letter, b':'] => letter.is_ascii_alphabetic(),
        [letter, b':', separator, ..] => letter.is_ascii_alphabetic() && matches!(separator, b'/' | b'\\'),
        _ => false,
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_spellings_importers_use() {
        for uri in ["file:///tmp/a%20b/resources", "file:/tmp/a%20b/resources", "file://localhost/tmp/a%20b/resources"] {
            for style in [PathStyle::Unix, PathStyle::Windows] {
                assert_eq!(resource_dir_in(uri, style), Some(PathBuf::from("/tmp/a b/resources")), "{uri} {style:?}");
            }
        }
    }

    #[test]
    fn a_drive_letter_loses_the_uris_leading_slash_on_windows_only() {
        for uri in [
            "file:///C:/x/resources",
            "file:/C:/x/resources",
            "file://localhost/C:/x/resources",
            "file:///C%3A/x/resources",
        ] {
            assert_eq!(resource_dir_in(uri, PathStyle::Windows), Some(PathBuf::from("C:/x/resources")), "{uri}");
            assert_eq!(resource_dir_in(uri, PathStyle::Unix), Some(PathBuf::from("/C:/x/resources")), "{uri}");
        }
        assert_eq!(
            resource_dir_in("file:///d:/Program%20Files/m/resources", PathStyle::Windows),
            Some(PathBuf::from("d:/Program Files/m/resources"))
        );
        assert_eq!(resource_dir_in("file:///C:", PathStyle::Windows), Some(PathBuf::from("C:")));
        // A folder whose name merely starts with a letter and a colon is no drive.
        assert_eq!(resource_dir_in("file:///C:x/resources", PathStyle::Windows), Some(PathBuf::from("/C:x/resources")));
        assert_eq!(resource_dir_in("file:///12:/x", PathStyle::Windows), Some(PathBuf::from("/12:/x")));
    }

    #[test]
    fn the_native_style_is_the_platforms() {
        assert_eq!(PathStyle::NATIVE == PathStyle::Windows, cfg!(windows));
        let expected = if cfg!(windows) { "C:/x/resources" } else { "/C:/x/resources" };
        assert_eq!(resource_dir("file:///C:/x/resources"), Some(PathBuf::from(expected)));
    }

    #[test]
    fn refuses_what_is_not_a_local_file_uri() {
        for uri in ["http://x/y", "file://server/share", "file:relative", "file:///bad%2", "file:///bad%zz"] {
            for style in [PathStyle::Unix, PathStyle::Windows] {
                assert_eq!(resource_dir_in(uri, style), None, "{uri} {style:?}");
            }
        }
    }
}
