//! How much of a recording can be trusted, before the mcap crate reads it.
//!
//! The mcap crate (0.26) checks a top-level record's length against the file, but not the
//! length of a record inside a chunk against the chunk: one flipped bit there makes it
//! reserve petabytes, and the process aborts (found by `react`'s fuzz target). So every
//! chunk is opened here first, within bounds — its declared uncompressed size capped, its
//! records' lengths checked against what is left of it — and reading stops before the first
//! chunk that does not hold together, as it stops at the cut of a truncated file.

use std::io::Read;

/// A chunk may not claim more than this once uncompressed: the recorder writes 4 MiB chunks.
const MAX_CHUNK: u64 = 256 << 20;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0f;

/// The length of the longest prefix of `bytes` made of whole records whose chunks all hold
/// together. `bytes` starts with the MCAP magic (checked by the caller).
pub fn sound_prefix(bytes: &[u8]) -> usize {
    let mut at = mcap::MAGIC.len();
    while let Some((op, body, next)) = record(bytes, at) {
        if op == OP_CHUNK && !chunk_holds_together(body) {
            break;
        }
        at = next;
        if op == OP_DATA_END {
            // The summary section follows: the crate checks it against the file.
            return bytes.len();
        }
    }
    at
}

/// The record at `at`: opcode, body, and where the next one starts.
fn record(bytes: &[u8], at: usize) -> Option<(u8, &[u8], usize)> {
    let op = *bytes.get(at)?;
    let len = u64::from_le_bytes(bytes.get(at + 1..at + 9)?.try_into().ok()?);
    let start = at + 9;
    let end = start.checked_add(usize::try_from(len).ok()?)?;
    Some((op, bytes.get(start..end)?, end))
}

fn chunk_holds_together(body: &[u8]) -> bool {
    let mut reader = Fields(body);
    let header = (|| {
        let _start_time = reader.u64()?;
        let _end_time = reader.u64()?;
        let uncompressed_size = reader.u64()?;
        let _crc = reader.u32()?;
        let compression = reader.string()?;
        let records_len = reader.u64()?;
        let records = reader.take(usize::try_from(records_len).ok()?)?;
        Some((uncompressed_size, compression, records))
    })();
    let Some((uncompressed_size, compression, records)) = header else {
        return false;
    };
    if uncompressed_size > MAX_CHUNK {
        return false;
    }
    let Some(content) = uncompress(compression, records, uncompressed_size as usize) else {
        return false;
    };
    if content.len() as u64 != uncompressed_size {
        return false;
    }
    let mut at = 0;
    while at < content.len() {
        match record(&content, at) {
            Some((_, _, next)) => at = next,
            None => return false,
        }
    }
    true
}

fn uncompress(compression: &[u8], data: &[u8], size: usize) -> Option<Vec<u8>> {
    match compression {
        b"" => Some(data.to_vec()),
        b"zstd" => {
            let mut out = Vec::with_capacity(size);
            // One byte past the declared size tells a chunk that holds more than it says.
            zstd::stream::read::Decoder::new(data)
                .ok()?
                .take(size as u64 + 1)
                .read_to_end(&mut out)
                .ok()?;
            Some(out)
        }
        // The recorder writes zstd, and this reader knows no other compression.
        _ => None,
    }
}

struct Fields<'a>(&'a [u8]);

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.0.len() {
            return None;
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(head)
    }

    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }

    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }

    fn string(&mut self) -> Option<&'a [u8]> {
        let len = self.u32()? as usize;
        self.take(len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record_bytes(op: u8, body: &[u8]) -> Vec<u8> {
        let mut out = vec![op];
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
        out
    }

    fn chunk(content: &[u8], declared: u64) -> Vec<u8> {
        let mut body = Vec::new();
        body.extend_from_slice(&0u64.to_le_bytes());
        body.extend_from_slice(&0u64.to_le_bytes());
        body.extend_from_slice(&declared.to_le_bytes());
        body.extend_from_slice(&0u32.to_le_bytes());
        body.extend_from_slice(&0u32.to_le_bytes()); // no compression
        body.extend_from_slice(&(content.len() as u64).to_le_bytes());
        body.extend_from_slice(content);
        record_bytes(OP_CHUNK, &body)
    }

    #[test]
    fn reading_stops_before_a_chunk_whose_records_overrun_it() {
        let inner = record_bytes(0x05, b"message");
        let good = chunk(&inner, inner.len() as u64);
        let mut overrun = inner.clone();
        overrun[1..9].copy_from_slice(&u64::MAX.to_le_bytes());
        let bad = chunk(&overrun, overrun.len() as u64);
        let lying = chunk(&inner, inner.len() as u64 + 1);
        let huge = chunk(&inner, MAX_CHUNK + 1);
        for (what, second) in [("overrun", bad), ("size", lying), ("huge", huge)] {
            let mut file = mcap::MAGIC.to_vec();
            file.extend_from_slice(&good);
            let sound = file.len();
            file.extend_from_slice(&second);
            file.extend_from_slice(&good);
            assert_eq!(sound_prefix(&file), sound, "{what}");
        }
        let mut whole = mcap::MAGIC.to_vec();
        whole.extend_from_slice(&good);
        whole.extend_from_slice(&record_bytes(OP_DATA_END, &[0; 4]));
        whole.extend_from_slice(b"summary and footer");
        assert_eq!(
            sound_prefix(&whole),
            whole.len(),
            "a sound file is read whole"
        );
        let cut = &whole[..whole.len() - 30];
        assert_eq!(sound_prefix(cut), mcap::MAGIC.len() + good.len());
    }
}
