//! The check of an OBJ file's faces before tobj reads it (tobj accepts faces it cannot honour).
//!
//! It reads the bytes as they are: a line of ASCII (every line of a usual OBJ) is split on the
//! bytes that `char::is_whitespace` calls white space, as tobj's `split_whitespace` splits it,
//! with no copy, no allocation and no decoding; a line with any other byte is decoded (invalid
//! UTF-8 replaced) and split by `split_whitespace` itself. Both ways find the same words, so
//! the check accepts and refuses exactly what a check of the decoded text would (tested below
//! against that check, kept as the oracle).

/// Checks every face line of an OBJ text: at least three vertices, and every position,
/// texture-coordinate and normal index (1-based, or negative: relative to the last defined)
/// within what is defined above the face. The error names the line.
pub(super) fn check_faces(bytes: &[u8]) -> Result<(), String> {
    // Vertices, texture coordinates and normals defined so far.
    let mut defined = [0i64; 3];
    let mut start = 0;
    let ends = memchr::memchr_iter(b'\n', bytes).chain([bytes.len()]);
    for (n, end) in ends.enumerate() {
        let line = &bytes[start..end];
        start = end + 1;
        if line.is_ascii() {
            let words = line.split(|&b| is_space(b)).filter(|w| !w.is_empty());
            check_line(words, &mut defined, n + 1)?;
        } else {
            let line = String::from_utf8_lossy(line);
            check_line(
                line.split_whitespace().map(str::as_bytes),
                &mut defined,
                n + 1,
            )?;
        }
    }
    Ok(())
}

/// The ASCII bytes that are white space to `char::is_whitespace`: tab, line feed, vertical
/// tab, form feed, carriage return and space (`u8::is_ascii_whitespace` leaves out the
/// vertical tab).
fn is_space(b: u8) -> bool {
    matches!(b, b'\t'..=b'\r' | b' ')
}

/// Counts a definition or checks a face, for the words of line `line`.
fn check_line<'a>(
    mut words: impl Iterator<Item = &'a [u8]> + Clone,
    defined: &mut [i64; 3],
    line: usize,
) -> Result<(), String> {
    match words.next() {
        Some(b"v") => defined[0] += 1,
        Some(b"vt") => defined[1] += 1,
        Some(b"vn") => defined[2] += 1,
        Some(b"f") => {
            let corners = words.clone().count();
            if corners < 3 {
                return Err(format!(
                    "line {line}: a face needs at least 3 vertices, this one has {corners}"
                ));
            }
            for corner in words {
                check_corner(corner, defined, line)?;
            }
        }
        _ => {}
    }
    Ok(())
}

/// One face vertex `v`, `v/t`, `v//n` or `v/t/n` (parts past the third are not read).
#[inline]
fn check_corner(corner: &[u8], defined: &[i64; 3], line: usize) -> Result<(), String> {
    let parts = corner.split(|&b| b == b'/').zip(defined).enumerate();
    for (k, (index, &count)) in parts {
        if index.is_empty() && k > 0 {
            continue; // `1//3`: no texture coordinate
        }
        let Some(i) = parse_index(index) else {
            let corner = String::from_utf8_lossy(corner);
            return Err(format!("line {line}: '{corner}' is not a face vertex"));
        };
        let resolved = if i < 0 { count + 1 + i } else { i };
        if resolved < 1 || resolved > count {
            let what = ["vertex", "texture coordinate", "normal"][k];
            return Err(format!(
                "line {line}: the face refers to {what} {i}, but {count} are defined before it"
            ));
        }
    }
    Ok(())
}

/// `index` read as `i64::from_str` reads it: an optional `+` or `-`, then one or more ASCII
/// digits, within range (summed downwards, so that `i64::MIN` is in range too).
fn parse_index(index: &[u8]) -> Option<i64> {
    let (negative, digits) = match index {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, index),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value = 0i64;
    for &d in digits {
        let d = d.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        value = value.checked_mul(10)?.checked_sub(i64::from(d))?;
    }
    if negative {
        Some(value)
    } else {
        value.checked_neg()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The check as it read the decoded text, before it read bytes: the oracle.
    fn check_text(bytes: &[u8]) -> Result<(), String> {
        let text = String::from_utf8_lossy(bytes);
        let (mut v, mut vt, mut vn) = (0i64, 0i64, 0i64);
        for (n, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            match words.next() {
                Some("v") => v += 1,
                Some("vt") => vt += 1,
                Some("vn") => vn += 1,
                Some("f") => {
                    let corners: Vec<&str> = words.collect();
                    if corners.len() < 3 {
                        return Err(format!(
                            "line {}: a face needs at least 3 vertices, this one has {}",
                            n + 1,
                            corners.len()
                        ));
                    }
                    for corner in corners {
                        for (k, (index, count)) in corner.split('/').zip([v, vt, vn]).enumerate() {
                            if index.is_empty() && k > 0 {
                                continue;
                            }
                            let what = ["vertex", "texture coordinate", "normal"][k];
                            let i: i64 = index.parse().map_err(|_| {
                                format!("line {}: '{corner}' is not a face vertex", n + 1)
                            })?;
                            let resolved = if i < 0 { count + 1 + i } else { i };
                            if resolved < 1 || resolved > count {
                                return Err(format!(
                                    "line {}: the face refers to {what} {i}, but {count} are defined before it",
                                    n + 1
                                ));
                            }
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    #[test]
    fn indices_are_read_as_i64_from_str_reads_them() {
        let cases = [
            "0",
            "1",
            "+1",
            "-1",
            "007",
            "-0",
            "+",
            "-",
            "",
            "+-1",
            "--1",
            "1x",
            "x1",
            " 1",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "99999999999999999999",
            "+9223372036854775807",
            "١",
        ];
        for case in cases {
            assert_eq!(
                parse_index(case.as_bytes()),
                case.parse::<i64>().ok(),
                "{case:?}"
            );
        }
    }

    #[test]
    fn faces_are_checked_as_the_decoded_text_is() {
        let cases: &[&[u8]] = &[
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nf -4 1 2\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2 2/2 3/2\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//4 2//4 3//4\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf +1 +2 3/\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 /3\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/1/1/junk\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
            // A vertical tab and a form feed between words: white space to both.
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf\x0b1\x0c2\t3\n",
            // A no-break space (U+00A0) and an ideographic space (U+3000) between words.
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1\u{a0}2\u{3000}3\n".as_bytes(),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1\u{a0}2\n".as_bytes(),
            // Invalid UTF-8 inside a word and on a line of its own.
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\xff\xfe\nf 1 2 3\xe2\x82\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n# \xe2\x82\nf 1 2 3\n",
            b"",
            b"\n\n f 1 2 3",
            b"   v 1 2 3\n\tf 1 1 1",
        ];
        for &obj in cases {
            assert_eq!(
                check_faces(obj),
                check_text(obj),
                "{:?}",
                String::from_utf8_lossy(obj)
            );
        }
    }

    #[test]
    fn random_lines_are_checked_as_the_decoded_text_is() {
        // Lines drawn from pieces that the two readings could part on: white space of both
        // kinds, separators, signs, empty parts, non-ASCII and invalid bytes.
        let pieces: &[&[u8]] = &[
            b"v",
            b"vt",
            b"vn",
            b"f",
            b"#",
            b" ",
            b"\t",
            b"\x0b",
            b"\r",
            b"/",
            b"//",
            b"1",
            b"2",
            b"-1",
            b"+3",
            b"0",
            b"x",
            b"12",
            "\u{a0}".as_bytes(),
            "\u{2003}".as_bytes(),
            "é".as_bytes(),
            b"\xff",
            b"\xe2\x82",
        ];
        let mut random = crate::geometry::test_numbers();
        let (mut accepted, mut refused) = (0, 0);
        for _ in 0..4000 {
            let mut obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n".to_vec();
            for _ in 0..1 + (random() * 4.0) as usize {
                obj.extend_from_slice(if random() < 0.5 { b"f " } else { b"v " });
                for _ in 0..(random() * 9.0) as usize {
                    obj.extend_from_slice(pieces[(random() * pieces.len() as f32) as usize]);
                }
                obj.push(b'\n');
            }
            let result = check_faces(&obj);
            assert_eq!(
                result,
                check_text(&obj),
                "{:?}",
                String::from_utf8_lossy(&obj)
            );
            match result {
                Ok(()) => accepted += 1,
                Err(_) => refused += 1,
            }
        }
        // Both outcomes drawn often, or the comparison says little.
        assert!(accepted > 400 && refused > 400, "{accepted} {refused}");
    }
}
