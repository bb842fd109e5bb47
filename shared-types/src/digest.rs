//! FNV-1a, 64 bits: a hash that is the same on every machine and release (std's is not),
//! for build keys and for checking that a message arrived exactly as it was sent.

#[derive(Debug, Clone)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Hashes `bytes` and then their length, so that ("ab", "c") and ("a", "bc") differ.
    pub fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        self.raw(bytes).raw(&(bytes.len() as u64).to_le_bytes())
    }

    /// Hashes `bytes` alone, so that a stream hashes the same however it is split.
    pub fn raw(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    pub fn number(&mut self, v: f64) -> &mut Self {
        self.bytes(&v.to_bits().to_le_bytes())
    }

    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// The build this process runs: the hash of its executable's bytes, read once. Build keys
/// include it, so that a saved build made by other code, committed or not, is not reused.
/// An executable that cannot be read gives a value of its own that matches nothing saved.
pub fn build_id() -> u64 {
    static ID: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *ID.get_or_init(|| {
        let hashed = std::env::current_exe().and_then(|exe| {
            let mut file = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(exe)?);
            let mut h = Fnv1a::default();
            loop {
                let chunk = std::io::BufRead::fill_buf(&mut file)?;
                if chunk.is_empty() {
                    return Ok(h.finish());
                }
                let n = chunk.len();
                h.raw(chunk);
                std::io::BufRead::consume(&mut file, n);
            }
        });
        hashed.unwrap_or_else(|_| {
            let mut h = Fnv1a::default();
            h.bytes(b"unreadable executable")
                .bytes(&std::process::id().to_le_bytes())
                .number(
                    std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .map_or(0.0, |d| d.as_secs_f64()),
                );
            h.finish()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distinguishes_what_it_should() {
        let h = |parts: &[&[u8]]| {
            let mut f = Fnv1a::default();
            for p in parts {
                f.bytes(p);
            }
            f.finish()
        };
        assert_eq!(h(&[b"abc"]), h(&[b"abc"]));
        assert_ne!(h(&[b"ab", b"c"]), h(&[b"a", b"bc"]));
        assert_ne!(h(&[b"abc"]), h(&[b"abd"]));
    }
}
