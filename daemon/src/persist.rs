//! Files under `--state-dir`, written durably (temp file + fsync + rename + fsync of the
//! directory) so that a crash never leaves a half-written parameter or mission file and a change
//! acknowledged after `write_atomic` returned survives a power cut or kill -9.
//!
//! The daemon's own state files carry an integrity line (`seal`): CRC-32 and line count of the
//! rest of the file, so that damage (a flipped byte, truncation, swapped lines) is detected on
//! load (`read_state`) instead of loading a plausible but wrong state. A file without the line
//! (hand-written, an older akrod) is still loaded, strictly, with a warning that it is unchecked.

use std::io::Write;
use std::path::{Path, PathBuf};

pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    write_durably(path, contents, 0o644)
}

/// `write_atomic` for a secret (the signing key): created with mode 0600, never world-readable
/// even for an instant.
pub fn write_atomic_private(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    write_durably(path, contents, 0o600)
}

fn write_durably(path: &Path, contents: &[u8], mode: u32) -> std::io::Result<()> {
    use std::os::unix::fs::OpenOptionsExt;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{}.tmp", path.file_name().and_then(|n| n.to_str()).unwrap_or("state")));
    let _ = std::fs::remove_file(&tmp);
    {
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).mode(mode).open(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    // The rename is durable only once the directory entry is (rename(2) alone may be lost).
    sync_dir(dir)
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

/// Start of the integrity line: `# akro-checksum crc32=<8 hex> lines=<n>` (a comment in TOML
/// and, after the header, in QGC WPL: pymavlink's `mavwp` reader — MAVProxy `wp load` — skips
/// `#` lines, as does `mission_file::from_wpl`).
pub const CHECK_TAG: &str = "# akro-checksum";

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = crc_any::CRCu32::crc32();
    c.digest(bytes);
    c.get_crc()
}

/// `body` with its integrity line: first in a TOML file, right after the `QGC WPL` header in a
/// WPL file (the header must stay the first line). At the top, not at the end, so that a
/// truncated file still carries it.
pub fn seal(body: &str) -> String {
    let line = format!("{CHECK_TAG} crc32={:08x} lines={}\n", crc32(body.as_bytes()), body.lines().count());
    if body.starts_with("QGC WPL") {
        let cut = body.find('\n').map_or(body.len(), |i| i + 1);
        let mut s = body[..cut].to_string();
        if !s.ends_with('\n') {
            s.push('\n');
        }
        s + &line + &body[cut..]
    } else {
        line + body
    }
}

/// Whether a state file carried its integrity line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrity {
    Checked,
    /// No integrity line: hand-written or from an older akrod (parsed strictly all the same).
    Unchecked,
}

/// The body of a state file (its integrity line removed and verified). Err: why it is damaged.
pub fn unseal(text: &str) -> Result<(String, Integrity), String> {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let tagged: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].starts_with(CHECK_TAG)).collect();
    let at = match tagged[..] {
        [] => return Ok((text.to_string(), Integrity::Unchecked)),
        [i] if i <= 1 => i,
        [i] => return Err(format!("integrity line out of place (line {})", i + 1)),
        _ => return Err("more than one integrity line".into()),
    };
    let fields = lines[at][CHECK_TAG.len()..].trim();
    let parse = || -> Option<(u32, usize)> {
        let mut crc = None;
        let mut n = None;
        for f in fields.split_whitespace() {
            match f.split_once('=')? {
                ("crc32", v) if v.len() == 8 => crc = Some(u32::from_str_radix(v, 16).ok()?),
                ("lines", v) => n = Some(v.parse().ok()?),
                _ => return None,
            }
        }
        Some((crc?, n?))
    };
    let (want_crc, want_lines) = parse().ok_or_else(|| format!("integrity line unreadable: `{}`", lines[at].trim_end()))?;
    let body: String = lines.iter().enumerate().filter(|&(i, _)| i != at).map(|(_, l)| *l).collect();
    let n = body.lines().count();
    if n != want_lines {
        return Err(format!("{n} lines, the integrity line says {want_lines} (truncated or extended)"));
    }
    let got = crc32(body.as_bytes());
    if got != want_crc {
        return Err(format!("checksum mismatch (crc32 {got:08x}, the integrity line says {want_crc:08x}): damaged content"));
    }
    Ok((body, Integrity::Checked))
}

/// Read a state file: Ok(None) when it does not exist (a fresh state dir), else its verified
/// body; Err names why it cannot be used (read error, not UTF-8, integrity).
pub fn read_state(path: &Path) -> Result<Option<(String, Integrity)>, String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot be read: {e}")),
    };
    let text = String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()))?;
    unseal(&text).map(Some)
}

/// Move a damaged state file aside to `<name>.corrupt-<UTC YYYYMMDDTHHMMSSZ>` (kept for the
/// post-mortem; the daemon then starts without it). Returns the new path.
pub fn keep_aside(path: &Path, unix_s: u64) -> std::io::Result<PathBuf> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("state");
    let stamp = utc_stamp(unix_s);
    let mut to = path.with_file_name(format!("{name}.corrupt-{stamp}"));
    let mut k = 1;
    while to.exists() {
        to = path.with_file_name(format!("{name}.corrupt-{stamp}-{k}"));
        k += 1;
    }
    std::fs::rename(path, &to)?;
    sync_dir(path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")))?;
    Ok(to)
}

/// UTC `YYYYMMDDTHHMMSSZ` of a Unix time (proleptic Gregorian calendar, days → civil date).
pub fn utc_stamp(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    // Shift the epoch to 0000-03-01 so that leap days fall at the end of a 400-year era's year.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}{month:02}{day:02}T{:02}{:02}{:02}Z", secs / 3600, secs / 60 % 60, secs % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("akrod-persist-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn replaces_whole_file_and_leaves_no_temp() {
        let dir = tmp_dir("atomic");
        let p = dir.join("a.toml");
        write_atomic(&p, b"one = 1\n").unwrap();
        write_atomic(&p, b"two = 2\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two = 2\n");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn private_files_are_mode_0600() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("akrod-persist-private-{}", std::process::id()));
        let p = dir.join("signing.key");
        write_atomic_private(&p, b"key = 1\n").unwrap();
        write_atomic_private(&p, b"key = 2\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "key = 2\n");
        assert_eq!(std::fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o600);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn seal_round_trips_and_detects_damage() {
        let wpl = "QGC WPL 110\n0\t1\t0\t16\n1\t0\t3\t22\n2\t0\t3\t21\n";
        let sealed = seal(wpl);
        assert!(sealed.starts_with("QGC WPL 110\n# akro-checksum crc32="), "{sealed}");
        assert_eq!(unseal(&sealed).unwrap(), (wpl.to_string(), Integrity::Checked));
        let toml = "A = 12.5\nB = 1.0\n";
        assert!(seal(toml).starts_with(CHECK_TAG));
        assert_eq!(unseal(&seal(toml)).unwrap().0, toml);
        assert_eq!(unseal(&seal("")).unwrap(), (String::new(), Integrity::Checked));
        // Truncated at a line boundary / inside a number, swapped lines, a changed byte.
        let s = seal(toml);
        let e = unseal(&s[..s.len() - "B = 1.0\n".len()]).unwrap_err();
        assert!(e.contains("1 lines, the integrity line says 2"), "{e}");
        assert!(unseal(&s[..s.len() - 4]).unwrap_err().contains("checksum mismatch"));
        let swapped = sealed.replace("1\t0\t3\t22\n2\t0\t3\t21\n", "2\t0\t3\t21\n1\t0\t3\t22\n");
        assert!(unseal(&swapped).unwrap_err().contains("checksum mismatch"));
        assert!(unseal(&sealed.replace("22", "23")).unwrap_err().contains("checksum mismatch"));
        assert!(unseal("# akro-checksum crc32=zz lines=1\nA = 1\n").unwrap_err().contains("unreadable"));
        assert!(unseal(&format!("{s}{s}")).unwrap_err().contains("more than one"));
        assert!(unseal(&format!("A = 1\nB = 2\n{s}")).unwrap_err().contains("out of place"));
        // No integrity line: taken as it is, unchecked.
        assert_eq!(unseal(toml).unwrap(), (toml.to_string(), Integrity::Unchecked));
    }

    #[test]
    fn read_state_names_missing_non_utf8_and_keeps_aside() {
        let dir = tmp_dir("read");
        let p = dir.join("params.toml");
        assert_eq!(read_state(&p).unwrap(), None, "a missing file is a fresh start");
        std::fs::write(&p, b"A = 1\xff\n").unwrap();
        assert_eq!(read_state(&p).unwrap_err(), "not UTF-8 text (byte 5)");
        let to = keep_aside(&p, 1_797_000_000).unwrap();
        assert_eq!(to.file_name().unwrap().to_str().unwrap(), "params.toml.corrupt-20261211T144000Z");
        assert!(!p.exists() && to.exists());
        std::fs::write(&p, b"x").unwrap();
        let to2 = keep_aside(&p, 1_797_000_000).unwrap();
        assert!(to2.to_str().unwrap().ends_with("corrupt-20261211T144000Z-1"), "{to2:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn utc_stamps() {
        assert_eq!(utc_stamp(0), "19700101T000000Z");
        assert_eq!(utc_stamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_stamp(1_709_251_199), "20240229T235959Z");
        assert_eq!(utc_stamp(4_102_444_800), "21000101T000000Z");
    }
}
