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
    let bytes = strip_bom(bytes);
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
    let bytes = line.as_bytes();
    if bytes.contains(&b',') {
        let mut start = 0;
        // Fields past `max_fields` are ignored unread, as they are unused.
        for n in 0..max_fields {
            let end = bytes[start..].iter().position(|&b| b == b',');
            let tok = line[start..end.map_or(bytes.len(), |e| start + e)].trim();
            // A trailing delimiter leaves one empty last field; TrackEval drops it too.
            if end.is_none() && tok.is_empty() {
                break;
            }
            out.push(parse_number(tok, n, names)?);
            match end {
                Some(e) => start += e + 1,
                None => break,
            }
        }
    } else {
        for (n, tok) in line.split_ascii_whitespace().take(max_fields).enumerate() {
            out.push(parse_number(tok, n, names)?);
        }
    }
    Ok(())
}

fn column_name(names: ColumnNames, i: usize) -> &'static str {
    names.get(i).copied().unwrap_or("extra")
}

/// `bytes` without a leading UTF-8 byte-order mark (Windows editors write one; it is not text).
pub(crate) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// The first 40 characters of a field for an error message, invisible ones (control characters,
/// byte-order marks, zero-width spaces) written as `\u{..}` escapes so that the message shows them.
fn clip(tok: &str) -> String {
    let mut s = String::new();
    for c in tok.chars().take(40) {
        if c.is_control() || matches!(c, '\u{feff}' | '\u{200b}'..='\u{200f}' | '\u{a0}') {
            s.extend(c.escape_unicode());
        } else {
            s.push(c);
        }
    }
    if tok.chars().count() > 40 {
        s.push('…');
    }
    s
}

/// Parses one field exactly as Python's `float()` would (correctly rounded), with a fast path for
/// plain integers and decimals.
fn parse_number(tok: &str, i: usize, names: ColumnNames) -> Result<f64, LineError> {
    let b = tok.as_bytes();
    let (neg, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    if let Some(v) = plain_decimal(digits) {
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

/// The value of `int` or `int.frac` (ASCII digits, at most 15 in all, at least one on each side of
/// a dot), or None for any other form. Exact, not approximate: below 2^53 the digits are an exact
/// f64, so is 10^k for k <= 22, and one IEEE division of two exact values is the correctly rounded
/// quotient (Clinger's fast path), the same number `str::parse` and Python's `float()` give.
fn plain_decimal(digits: &[u8]) -> Option<f64> {
    const POW10: [f64; 16] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
    ];
    let (int, frac) = match digits.iter().position(|&b| b == b'.') {
        Some(dot) if dot > 0 && dot + 1 < digits.len() => (&digits[..dot], &digits[dot + 1..]),
        Some(_) => return None,
        None => (digits, &digits[digits.len()..]),
    };
    if int.is_empty() || int.len() + frac.len() > 15 {
        return None;
    }
    let mut m: u64 = 0;
    for &d in int.iter().chain(frac) {
        if !d.is_ascii_digit() {
            return None;
        }
        m = m * 10 + (d - b'0') as u64;
    }
    Some(m as f64 / POW10[frac.len()])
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
    fn a_leading_byte_order_mark_is_skipped_and_invisible_characters_are_shown() {
        assert_eq!(
            rows("\u{feff}1,2\n3,4").unwrap(),
            vec![vec![1., 2.], vec![3., 4.]]
        );
        let (line, e) = rows("1,2\n\u{feff}3,4").unwrap_err();
        assert_eq!(line, 2);
        assert_eq!(
            e.to_string(),
            "column 1 (frame): `\\u{feff}3` is not a number"
        );
        let (_, e) = rows("1,\u{0}2").unwrap_err();
        assert_eq!(e.to_string(), "column 2 (id): `\\u{0}2` is not a number");
    }

    #[test]
    fn numbers_match_python_float() {
        let v = rows("0.1,-12.345678901234567,1e3,+7,-0").unwrap();
        assert_eq!(v[0], vec![0.1, -12.345678901234567, 1000.0, 7.0, -0.0]);
    }

    proptest::proptest! {
        #[test]
        fn the_decimal_fast_path_is_exact(
            int in "[0-9]{1,9}",
            frac in "[0-9]{1,9}",
            neg in proptest::bool::ANY,
        ) {
            let tok = format!("{}{int}.{frac}", if neg { "-" } else { "" });
            let want: f64 = tok.parse().unwrap();
            let got = parse_number(&tok, 0, N).unwrap();
            proptest::prop_assert_eq!(got.to_bits(), want.to_bits(), "{}", tok);
        }

        #[test]
        fn fields_beyond_the_limit_are_ignored(
            cells in proptest::collection::vec(-1000i32..1000, 1..12),
            limit in 1usize..12,
            comma in proptest::bool::ANY,
        ) {
            let sep = if comma { "," } else { " " };
            let line: Vec<String> = cells.iter().map(|c| format!("{}.{:02}", c, c.unsigned_abs() % 100)).collect();
            let mut out = Vec::new();
            parse_fields(&line.join(sep), N, limit, &mut out).unwrap();
            let want: Vec<f64> = line.iter().take(limit).map(|t| t.parse().unwrap()).collect();
            proptest::prop_assert_eq!(out, want);
        }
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
