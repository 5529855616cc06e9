//! Typed arrays: `f64` matrices as little-endian bytes with their shape.
//!
//! A matrix is stored as its column-major data (nalgebra's storage order: element `(i, j)` of
//! an `r x c` matrix is at index `i + j r`), each `f64` as its 8 little-endian bytes, next to
//! `rows` and `cols`. The encoding is the IEEE 754 bit pattern, so decoding gives back the
//! exact same bits on every machine.

use nalgebra::DMatrix;

use crate::SkillDbError;

/// Encode `data` as little-endian IEEE 754 bytes (8 per value).
pub fn encode_f64_le(data: &[f64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() * 8);
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Decode little-endian IEEE 754 bytes into `f64` values.
///
/// # Errors
/// [`SkillDbError::Corrupt`] when the length is not a multiple of 8.
pub fn decode_f64_le(bytes: &[u8]) -> Result<Vec<f64>, SkillDbError> {
    if bytes.len() % 8 != 0 {
        return Err(SkillDbError::Corrupt {
            what: format!("array blob of {} bytes is not a multiple of 8", bytes.len()),
        });
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8")))
        .collect())
}

/// Rebuild a matrix from a blob and its shape, checking the length.
pub(crate) fn matrix_from_blob(
    what: &str,
    rows: i64,
    cols: i64,
    bytes: &[u8],
) -> Result<DMatrix<f64>, SkillDbError> {
    let (Ok(r), Ok(c)) = (usize::try_from(rows), usize::try_from(cols)) else {
        return Err(SkillDbError::Corrupt {
            what: format!("{what}: negative shape {rows}x{cols}"),
        });
    };
    let data = decode_f64_le(bytes)?;
    if r.checked_mul(c) != Some(data.len()) {
        return Err(SkillDbError::Corrupt {
            what: format!("{what}: {} values for shape {r}x{c}", data.len()),
        });
    }
    Ok(DMatrix::from_vec(r, c, data))
}

/// First non-finite value of `m`, as an error naming `what`.
pub(crate) fn check_finite(
    what: impl FnOnce() -> String,
    data: &[f64],
) -> Result<(), SkillDbError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(SkillDbError::NonFinite { what: what(), index }),
    }
}

/// Check the shape of `m` against the expected one.
pub(crate) fn check_shape(
    what: impl FnOnce() -> String,
    m: &DMatrix<f64>,
    expected_rows: usize,
    expected_cols: usize,
) -> Result<(), SkillDbError> {
    if m.nrows() != expected_rows || m.ncols() != expected_cols {
        return Err(SkillDbError::Shape {
            what: what(),
            rows: m.nrows(),
            cols: m.ncols(),
            expected_rows,
            expected_cols,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blob_round_trip_keeps_every_bit() {
        // Includes -0.0, subnormals, extremes, NaN with a payload: the encoding is the bit
        // pattern, so every one must come back identical.
        let vals = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::from_bits(0x7ff8_0000_dead_beef),
            1.0 / 3.0,
        ];
        let back = decode_f64_le(&encode_f64_le(&vals)).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&vals), bits(&back));
    }

    #[test]
    fn blob_is_little_endian_column_major() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        let b = encode_f64_le(m.as_slice());
        // Column-major: 1, 3, 2, 4; 1.0 = 0x3ff0000000000000, LE: last byte 0x3f.
        assert_eq!(&b[0..8], &1.0f64.to_le_bytes());
        assert_eq!(&b[8..16], &3.0f64.to_le_bytes());
        assert_eq!(b[7], 0x3f);
        let back = matrix_from_blob("m", 2, 2, &b).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn bad_blobs_are_reported_not_panicked() {
        assert!(matches!(decode_f64_le(&[0; 7]), Err(SkillDbError::Corrupt { .. })));
        assert!(matches!(
            matrix_from_blob("m", 2, 3, &[0; 8 * 5]),
            Err(SkillDbError::Corrupt { .. })
        ));
        assert!(matches!(matrix_from_blob("m", -1, 3, &[]), Err(SkillDbError::Corrupt { .. })));
    }
}
