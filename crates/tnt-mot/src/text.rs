//! Low-level reader for MOTChallenge CSV text: comma- or whitespace-separated numbers, one record a line.

use crate::error::LineError;

/// Column names used in error messages, by 0-based index.
pub(crate) type ColumnNames = &'static [&'static str];

/// Splits `bytes` into non-empty lines and parses each into `fields` (reused, no allocation per line),
/// calling `f(line_number, fields)`. Stops at the first error and returns it with its 1-based line.
pub(crate) fn for_each_record<F>(
    bytes: &[u8],
    names: ColumnNames,
    max_fields: usize,
    mut f: F,
) -> Result<(), (usize, LineError)>
where
    F: FnMut(usize, &[f64]) -> Result<(), LineError>,
{
    let mut fields: Vec<f64> = Vec::with_capacity(16);
    for (idx, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = idx + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let line = std::str::from_utf8(raw).map_err(|_| (line_no, LineError::NotUtf8))?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        fields.clear();
        parse_fields(line, names, max_fields, &mut fields).map_err(|e| (line_no, e))?;
        f(line_no, &fields).map_err(|e| (line_no, e))?;
    }
    Ok(())
}

fn parse_fields(
    line: &str,
    names: ColumnNames,
    max_fields: usize,
    out: &mut Vec<f64>,
) -> Result<(), LineError> {
    let comma = line.contains(',');
    let mut push = |i: usize, tok: &str| -> Result<(), LineError> {
        if i >= max_fields {
            return Ok(());
        }
        out.push(parse_number(tok, i, names)?);
        Ok(())
    };
    let mut n = 0;
    if comma {
        let mut parts = line.split(',').peekable();
        while let Some(tok) = parts.next() {
            let tok = tok.trim();
            // A trailing delimiter leaves one empty last field; TrackEval drops it too.
            if tok.is_empty() && parts.peek().is_none() {
                break;
            }
            push(n, tok)?;
            n += 1;
        }
    } else {
        for tok in line.split_ascii_whitespace() {
            push(n, tok)?;
            n += 1;
        }
    }
    Ok(())
}

fn column_name(names: ColumnNames, i: usize) -> &'static str {
    names.get(i).copied().unwrap_or("extra")
}

fn clip(tok: &str) -> String {
    let mut s: String = tok.chars().take(40).collect();
    if tok.chars().count() > 40 {
        s.push('…');
    }
    s
}

/// Parses one field exactly as Python's `float()` would (correctly rounded), with a fast path for integers.
fn parse_number(tok: &str, i: usize, names: ColumnNames) -> Result<f64, LineError> {
    let b = tok.as_bytes();
    let (neg, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    if !digits.is_empty() && digits.len() <= 15 && digits.iter().all(u8::is_ascii_digit) {
        let mut v: i64 = 0;
        for &d in digits {
            v = v * 10 + (d - b'0') as i64;
        }
        let v = v as f64;
        return Ok(if neg { -v } else { v });
    }
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(LineError::NonFinite {
            column: i + 1,
            name: column_name(names, i),
            field: clip(tok),
        }),
        Err(_) => Err(LineError::NotNumeric {
            column: i + 1,
            name: column_name(names, i),
            field: clip(tok),
        }),
    }
}

/// Converts a parsed field to a whole number, or says which column is not one.
pub(crate) fn whole(v: f64, i: usize, names: ColumnNames) -> Result<i64, LineError> {
    if v.fract() != 0.0 || v.abs() > 9.0e15 {
        return Err(LineError::NotInteger {
            column: i + 1,
            name: column_name(names, i),
            field: format!("{v}"),
        });
    }
    Ok(v as i64)
}

/// Checks the record has at least `expected` columns.
pub(crate) fn need(fields: &[f64], expected: usize, layout: &'static str) -> Result<(), LineError> {
    if fields.len() < expected {
        return Err(LineError::TooFewColumns {
            expected,
            found: fields.len(),
            layout,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    const N: ColumnNames = &["frame", "id", "x"];

    fn rows(s: &str) -> Result<Vec<Vec<f64>>, (usize, LineError)> {
        let mut v = Vec::new();
        for_each_record(s.as_bytes(), N, 16, |_, f| {
            v.push(f.to_vec());
            Ok(())
        })?;
        Ok(v)
    }

    #[test]
    fn commas_spaces_and_trailing_delimiters() {
        assert_eq!(
            rows("1,2,3.5\n\n 4 5 6 \r\n7, 8, 9,\n").unwrap(),
            vec![vec![1., 2., 3.5], vec![4., 5., 6.], vec![7., 8., 9.]]
        );
    }

    #[test]
    fn numbers_match_python_float() {
        let v = rows("0.1,-12.345678901234567,1e3,+7,-0").unwrap();
        assert_eq!(v[0], vec![0.1, -12.345678901234567, 1000.0, 7.0, -0.0]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = rows("1,2,3\n1,x,3\n").unwrap_err();
        assert_eq!(e.0, 2);
        assert!(matches!(e.1, LineError::NotNumeric { column: 2, .. }));
        let e = rows("1,2,nan\n").unwrap_err();
        assert!(matches!(e.1, LineError::NonFinite { column: 3, .. }));
        let e = rows("1,2,inf\n").unwrap_err();
        assert!(matches!(e.1, LineError::NonFinite { .. }));
        let e = rows("1,2,\u{0}\n").unwrap_err();
        assert!(matches!(e.1, LineError::NotNumeric { .. }));
    }
}
