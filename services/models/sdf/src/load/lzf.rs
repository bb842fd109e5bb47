//! LZF decompression, as PCL's `binary_compressed` PCD files need it.
//!
//! The format is liblzf's: a control byte below 32 starts a run of `ctrl + 1` literal bytes;
//! any other control byte is a back reference of length `(ctrl >> 5) + 2` (with an extension
//! byte when the 3-bit length is 7) to `((ctrl & 0x1f) << 8) + next + 1` bytes behind.

use super::ParseError;

/// Decompresses `input` into exactly `expected_len` bytes. The error has no line: the data
/// is binary.
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, ParseError> {
    // A header may promise any size: reserve no more than LZF could expand this input to
    // (a 2-byte back reference yields at most 264 bytes), and let the data prove the rest.
    let mut out = Vec::with_capacity(expected_len.min(input.len().saturating_mul(132)));
    let mut ip = 0;
    let truncated = || ParseError::new("the compressed data ends inside a block");
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let run = ctrl + 1;
            let literal = input.get(ip..ip + run).ok_or_else(truncated)?;
            if out.len() + run > expected_len {
                return Err(overflow(expected_len));
            }
            out.extend_from_slice(literal);
            ip += run;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or_else(truncated)? as usize;
                ip += 1;
            }
            len += 2;
            let low = *input.get(ip).ok_or_else(truncated)? as usize;
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + low + 1;
            if back > out.len() {
                return Err(ParseError::new(format!(
                    "a back reference reaches {back} bytes behind, before the start of the data"
                )));
            }
            if out.len() + len > expected_len {
                return Err(overflow(expected_len));
            }
            // Byte by byte: the reference may overlap the bytes it produces (runs).
            let start = out.len() - back;
            for k in 0..len {
                out.push(out[start + k]);
            }
        }
    }
    if out.len() != expected_len {
        return Err(ParseError::new(format!(
            "the data decompresses to {} bytes, the header promises {expected_len}",
            out.len()
        )));
    }
    Ok(out)
}

fn overflow(expected_len: usize) -> ParseError {
    ParseError::new(format!(
        "the data decompresses to more than the {expected_len} bytes the header promises"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_what_the_reference_encoder_wrote() {
        // Repetitive enough for back references, varied enough for literals.
        let data: Vec<u8> = (0..20_000u32)
            .flat_map(|i| ((i / 7) as f32 * 0.25).to_le_bytes())
            .collect();
        let packed = lzf::compress(&data).unwrap();
        assert!(
            packed.len() < data.len() / 2,
            "the test data should compress"
        );
        assert_eq!(decompress(&packed, data.len()).unwrap(), data);
    }

    #[test]
    fn rejects_truncated_and_inconsistent_data() {
        let data = vec![7u8; 1000];
        let packed = lzf::compress(&data).unwrap();
        for cut in 1..packed.len() {
            assert!(
                decompress(&packed[..cut], data.len()).is_err(),
                "cut at {cut}"
            );
        }
        assert!(decompress(&packed, data.len() - 1).is_err());
        assert!(decompress(&packed, data.len() + 1).is_err());
        // A back reference as the very first block points before the start.
        assert!(decompress(&[0xe0, 0x00, 0x00], 10).is_err());
    }
}
