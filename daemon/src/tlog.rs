//! Telemetry log as MAVProxy writes it: for every frame, an 8-byte big-endian (`>Q`) wall-clock
//! timestamp in µs since the Unix epoch followed by the raw frame. `mavlogdump.py` reads it.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub struct Tlog {
    out: BufWriter<std::fs::File>,
    pub path: PathBuf,
}

impl Tlog {
    /// Create `<dir>/logs/akrod-<unix seconds>-<pid>.tlog`.
    pub fn create(state_dir: &Path, unix_us: u64) -> std::io::Result<Self> {
        let dir = state_dir.join("logs");
        std::fs::create_dir_all(&dir)?;
        let path = dir.join(format!("akrod-{}-{}.tlog", unix_us / 1_000_000, std::process::id()));
        let f = std::fs::File::create(&path)?;
        Ok(Self { out: BufWriter::with_capacity(1 << 16, f), path })
    }

    pub fn write(&mut self, unix_us: u64, frame: &[u8]) -> std::io::Result<()> {
        self.out.write_all(&unix_us.to_be_bytes())?;
        self.out.write_all(frame)
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

impl Drop for Tlog {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_layout_is_big_endian_timestamp_then_frame() {
        let dir = std::env::temp_dir().join(format!("akrod-tlog-{}", std::process::id()));
        let path;
        {
            let mut t = Tlog::create(&dir, 1_700_000_000_123_456).unwrap();
            t.write(0x0102030405060708, &[0xFD, 1, 2]).unwrap();
            path = t.path.clone();
        }
        let b = std::fs::read(&path).unwrap();
        assert_eq!(b, vec![1, 2, 3, 4, 5, 6, 7, 8, 0xFD, 1, 2]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
