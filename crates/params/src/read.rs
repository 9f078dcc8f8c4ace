//! Reading an input file with a size limit, refusing anything but a regular file.
//!
//! Every file the tool reads as input goes through [`read_limited`]: a FIFO would block the
//! read forever, `/dev/zero` never ends, a directory is not a file, and a huge file would be
//! read whole into memory. The metadata is checked first (so a FIFO is never opened) and the
//! read stops one byte past the limit (so a file that grows after the check is still
//! refused).

use std::io::{self, Read};
use std::path::Path;

/// Settings and TOML files (scenario, `relay.file`, sweep file and its `base`, channel map,
/// relay settings, COMTRADE `.cfg`): the largest hand-written or generated settings are a
/// few kilobytes; 16 MiB leaves three orders of magnitude and still fits in memory at once.
pub const TEXT_LIMIT: u64 = 16 << 20;

/// Data files (COMTRADE `.dat`/`.cff`, sweep results for `map`): read whole into memory.
/// A 60 s record at 20 kHz with 100 analog channels in ASCII is about 1 GiB; a results
/// table of a million points is far below it. Anything larger is refused rather than
/// exhausting memory.
pub const DATA_LIMIT: u64 = 1 << 30;

/// The bytes of `path`, at most `limit` of them. Not a regular file (FIFO, device,
/// directory, socket) is an [`io::ErrorKind::InvalidInput`] error, a larger file a
/// [`io::ErrorKind::FileTooLarge`] one; both say what was wrong and the limit.
pub fn read_limited(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a FIFO, device or socket)"
        };
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{what}; expected a regular file"),
        ));
    }
    let too_large = |size: String| {
        io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("the file is {size} bytes, more than the limit of {limit} bytes"),
        )
    };
    if meta.len() > limit {
        return Err(too_large(meta.len().to_string()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("the file grew past the limit of {limit} bytes while being read"),
        ));
    }
    Ok(bytes)
}

/// [`read_limited`] as UTF-8 text (with [`TEXT_LIMIT`]).
pub fn read_text_limited(path: &Path) -> io::Result<String> {
    String::from_utf8(read_limited(path, TEXT_LIMIT)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_directories_devices_and_oversized_files() {
        let dir = std::env::temp_dir().join(format!("gfmswing-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_limited(&dir, 10).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("directory"), "{e}");
        if Path::new("/dev/zero").exists() {
            let e = read_limited(Path::new("/dev/zero"), 10).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{e}");
        }
        let f = dir.join("big");
        std::fs::write(&f, [b'x'; 11]).unwrap();
        let e = read_limited(&f, 10).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::FileTooLarge);
        assert!(e.to_string().contains("limit of 10 bytes"), "{e}");
        assert_eq!(read_limited(&f, 11).unwrap().len(), 11);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
