//! Decoding the `fmuResourceLocation` URI that importers pass to fmi2Instantiate.

use std::path::PathBuf;

/// The local directory named by a `file:` URI, in the spellings importers use:
/// `file:///abs/path`, `file:/abs/path`, `file://localhost/abs/path`, with
/// percent-encoded bytes decoded. Anything else (another scheme, a remote host,
/// a malformed escape) gives `None`.
pub fn resource_dir(uri: &str) -> Option<PathBuf> {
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
    percent_decode(path).map(PathBuf::from)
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
            assert_eq!(resource_dir(uri), Some(PathBuf::from("/tmp/a b/resources")), "{uri}");
        }
    }

    #[test]
    fn refuses_what_is_not_a_local_file_uri() {
        for uri in ["http://x/y", "file://server/share", "file:relative", "file:///bad%2", "file:///bad%zz"] {
            assert_eq!(resource_dir(uri), None, "{uri}");
        }
    }
}
