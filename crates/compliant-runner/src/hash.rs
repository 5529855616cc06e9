//! The one stable fingerprint of the runner: 64-bit FNV-1a, as 16 hex digits. It names skills
//! (`<experiment>-<hash>`), demonstration files and the summary's `config_hash`, so it must not
//! change between runs, machines or versions.

/// 64-bit FNV-1a of the concatenation of `chunks`, hex.
pub fn fnv1a_hex(chunks: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in chunks {
        for b in c.iter() {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// 64-bit FNV-1a of `bytes`, hex.
pub fn fnv_hex(bytes: &[u8]) -> String {
    fnv1a_hex(&[bytes])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_chunking() {
        // The FNV-1a 64 test vectors of the reference implementation.
        assert_eq!(fnv_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv_hex(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv_hex(b"foobar"), "85944171f73967e8");
        assert_eq!(fnv1a_hex(&[b"foo", b"", b"bar"]), fnv_hex(b"foobar"));
    }
}
