//! Tests of the CSV reader (`super`): layouts, the fast path against the csv crate, units and errors.

use super::*;

fn h(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn header_styles() {
    let (lay, (_, states, t)) = layout(&h(&[
        "Timestamp",
        "FootLeftX",
        "FootLeftY",
        "FootLeftZ",
        "Foot_R_x",
        "Foot_R_y",
        "Foot_R_z",
        "Ankle.L.X",
        "Ankle.L.Y",
        "Ankle.L.Z",
        "Foot_R_state",
        "HipDX",
    ]))
    .unwrap();
    assert_eq!(lay.joint_names, vec!["FootLeft", "Foot_R", "Ankle.L"]);
    assert_eq!(lay.joint_columns[1], [4, 5, 6]);
    assert_eq!(states[1], Some(10));
    assert_eq!(t, Some(TimeUnit::Ms));
    assert_eq!(lay.time_column, Some(0));
}

#[test]
fn ucalgary_continuation_columns() {
    let (lay, (_, _, t)) = layout(&h(&[
        "Foot Left X",
        " Y",
        " Z",
        " Ankle Left X",
        " Y",
        " Z ",
        "HipDX",
    ]))
    .unwrap();
    assert_eq!(lay.joint_names, vec!["Foot Left", "Ankle Left"]);
    assert_eq!(lay.joint_columns[1], [3, 4, 5]);
    assert_eq!(t, None);
}

#[test]
fn rows_parse_and_errors_name_the_line() {
    let ok = b"time,AX,AY,AZ\n0,1,2,3\n0.5,,nan,1\n";
    let raw = parse(ok).unwrap();
    assert_eq!(raw.n_frames(), 2);
    assert_eq!(raw.times.as_deref(), Some(&[0.0, 0.5][..]));
    assert!(raw.positions[1][0].is_nan());
    let bad = b"time,AX,AY,AZ\n0,1,2,3\n0.5,1,abc,1\n";
    let e = parse(bad).unwrap_err().to_string();
    assert!(
        e.contains("line 3") && e.contains("AY") && e.contains("abc"),
        "{e}"
    );
    let ragged = b"time,AX,AY,AZ\n0,1,2\n";
    assert!(parse(ragged)
        .unwrap_err()
        .to_string()
        .contains("ragged row"));
    assert!(parse(b"time,AX,AY,AZ\n")
        .unwrap_err()
        .to_string()
        .contains("header only"));
    assert!(parse(b"").unwrap_err().to_string().contains("empty file"));
}

/// Everything `parse` produces, for comparing the fast row loop with the csv crate's.
fn summary(r: Result<RawTake>) -> String {
    match r {
        Err(e) => format!("error: {e}"),
        Ok(raw) => {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            format!(
                "{:?} {:?} {:?} {:?} {:?} {:?} {:?}",
                raw.joint_names,
                raw.positions.iter().map(|p| bits(p)).collect::<Vec<_>>(),
                raw.tracking,
                raw.lines,
                raw.times.as_deref().map(bits),
                raw.floor.map(|f| (bits(&f.normal), f.d.to_bits())),
                raw.metadata
            )
        }
    }
}

fn check_same(bytes: &[u8]) {
    let (fast, slow) = (
        summary(parse_rows(bytes, true)),
        summary(parse_rows(bytes, false)),
    );
    assert!(
        fast == slow,
        "{:?}\nfast: {fast}\nslow: {slow}",
        String::from_utf8_lossy(&bytes[..bytes.len().min(300)])
    );
}

#[test]
fn fast_rows_read_like_the_csv_crate() {
    let cases: &[&[u8]] = &[
        b"time,AX,AY,AZ\n0,1,2,3\n0.5,,nan,1\n",
        b"time,AX,AY,AZ\r\n0,1,2,3\r\n\r\n0.5,1,2,1\r\n",
        b"time,AX,AY,AZ\r0,1,2,3\r0.5,1,2,1",
        b"# comment\ntime,AX,AY,AZ\n#x\n0,1,2,3\n  \n , , \n0.5,1e-3,-2,+1\n",
        b"time,AX,AY,AZ,\n0,1,2,3,\n0.5,4,5,6,\n",
        b"time,AX,AY,AZ\n0,1,2,3\n0.5,1,abc,1\n",
        b"time,AX,AY,AZ\n0,1,2\n",
        b"time,AX,AY,AZ\n0,1,2,3,4\n",
        b"time,AX,AY,AZ\n0,1,2,\xff\n",
        b"time,AX,AY,AZ\n,1,2,3\n",
        b"time,AX,AY,AZ\n0, inf ,2,3\n1, 1.5 ,\t2\t,3\n",
        b"time,AX,AY,AZ\n0,12345678901234567890.5,2,3\n",
        b"Timestamp,AX,AY,AZ,AState\n0,1,2,3,2\n10,1,2,3,Inferred\n20,1,2,3,x\n",
        b"Timestamp,AX,AY,AZ,AState\n0,1,2,3,2\n10,1,2,3,1\n20,1,2,3,0\n30,1,2,3, 3 \n",
        b"FloorClipPlaneX,FloorClipPlaneY,FloorClipPlaneZ,FloorClipPlaneW,AX,AY,AZ\n0,1,0,0.8,1,1,1\n0,1,0,0.8,1,1,1\n",
        b"time,AX,AY,AZ\n",
        b"time,AX,AY,AZ\n\n\n",
        b"time,AX,AY,AZ\n0,1,2,3\n#\n#",
    ];
    for c in cases {
        check_same(c);
    }
    // Random rows over the bytes that matter to splitting and number parsing.
    let mut state = 0x853C49E6748FEA9Bu64;
    let alphabet = b"0123456789012345678901234567890123456789,,,,,,,..--+eE \t\r\n\n#xn";
    for _ in 0..3000 {
        let mut data = b"time,AX,AY,AZ,AState\n".to_vec();
        let len = 10 + (state % 300) as usize;
        for _ in 0..len {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            data.push(alphabet[(state >> 33) as usize % alphabet.len()]);
        }
        check_same(&data);
    }
    // Long enough to be read on two threads: clean, with an error in the second half only, and with errors
    // in both halves (the first one is reported).
    let long = |bad: &[usize]| {
        let mut d = b"Timestamp,AX,AY,AZ,AState,BX,BY,BZ\r\n".to_vec();
        for i in 0..(3 * PARALLEL_ROWS) {
            let row = if bad.contains(&i) {
                format!("{},1,x,3,2,4,5,6\r\n", 33 * i)
            } else {
                format!(
                    "{},{}.25,-0.{i:06},3e-2,{},, 5 ,6\r\n",
                    33 * i,
                    i % 7,
                    i % 3
                )
            };
            d.extend_from_slice(row.as_bytes());
            if i % 1000 == 7 {
                d.extend_from_slice(b"# note\r\n\r\n");
            }
        }
        d
    };
    for bad in [
        &[][..],
        &[2 * PARALLEL_ROWS][..],
        &[100, 2 * PARALLEL_ROWS][..],
    ] {
        check_same(&long(bad));
    }
    // Every real CSV take in the shared data folder, when present.
    let root = std::path::Path::new("../shared/data");
    let mut stack = vec![root.to_path_buf()];
    let mut n = 0;
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("csv")) {
                if let Ok(b) = std::fs::read(&p) {
                    check_same(&b);
                    n += 1;
                }
            }
        }
    }
    if n == 0 {
        eprintln!(
            "no CSV files under {}: real-data comparison skipped",
            root.display()
        );
    }
}

/// `bytes` (a comma file with point decimals) as a spreadsheet in a decimal-comma locale or a tab logger
/// writes it.
fn dialect(bytes: &[u8], delimiter: u8) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::new();
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let l = if i > 0 && delimiter == b';' {
            line.replace(',', ";").replace('.', ",")
        } else {
            line.replace(',', &(delimiter as char).to_string())
        };
        out.push_str(&l);
    }
    out.into_bytes()
}

#[test]
fn semicolon_decimal_comma_and_tab_files_read_like_comma_files() {
    let cases: &[&[u8]] = &[
        b"time,AX,AY,AZ\n0,1.5,2,3\n0.5,,nan,-1e-3\n",
        b"\xEF\xBB\xBFTimestamp,AX,AY,AZ,AState\r\n0,1.25,2,3,2\r\n33.3,1,2.75,3,1\r\n",
        b"# note\n\ntime,A X,A Y,A Z,Other\n0, 1.5 ,2,3,x\n1,.5,5.,3,y\n",
    ];
    for c in cases {
        let want = summary(parse(c));
        for d in [b';', b'\t'] {
            let v = dialect(c, d);
            assert_eq!(sniff_delimiter(&v), d);
            let got = summary(parse(&v));
            // The metadata notes the dialect; everything else is the comma file's.
            let strip = |s: &str| s.split(" {").next().unwrap_or("").to_string();
            assert_eq!(strip(&got), strip(&want), "{}", String::from_utf8_lossy(&v));
            check_same(&v);
        }
    }
    let raw = parse(b"time;AX;AY;AZ\n0;1,5;2;3\n1;1;2;3\n").unwrap();
    assert_eq!(raw.positions[0], [1.5, 2.0, 3.0]);
    assert_eq!(
        raw.metadata.get("csv_delimiter").map(String::as_str),
        Some(";")
    );
    assert_eq!(
        raw.metadata.get("csv_decimal").map(String::as_str),
        Some(",")
    );
    // Errors name the cell as the file writes it.
    let e = parse(b"time;AX;AY;AZ\n0;1,5;2;3\n1;1;2,x;3\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 3") && e.contains("AY") && e.contains("'2,x'"),
        "{e}"
    );
    let e = parse(b"time\tAX\tAY\tAZ\n0\t1\t2\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ragged row: 3 fields where the header has 4"),
        "{e}"
    );
    // A comma file is still a comma file, also with semicolons in an ignored column's name.
    assert_eq!(sniff_delimiter(b"time,AX,AY,AZ,a;b\n"), b',');
    assert_eq!(sniff_delimiter(b"\n# x;y;z\n\"a,b\";AX;AY;AZ\n"), b';');
    assert_eq!(sniff_delimiter(b""), b',');
    // Random rows of each dialect: the fast loop reads them as the csv crate does.
    let mut state = 0x2545F4914F6CDD1Du64;
    for (head, alphabet) in [
        (
            &b"time;AX;AY;AZ;AState\n"[..],
            &b"0123456789012345678901234567890123456789;;;;;;;,,..--+eE \t\r\n\n#xn"[..],
        ),
        (
            &b"time\tAX\tAY\tAZ\tAState\n"[..],
            &b"0123456789012345678901234567890123456789\t\t\t\t\t\t,..--+eE  \r\n\n#xn"[..],
        ),
    ] {
        for _ in 0..2000 {
            let mut data = head.to_vec();
            let len = 10 + (state % 300) as usize;
            for _ in 0..len {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                data.push(alphabet[(state >> 33) as usize % alphabet.len()]);
            }
            check_same(&data);
        }
    }
}

#[test]
fn floor_clip_plane_columns() {
    let csv = b"FloorClipPlaneX,FloorClipPlaneY,FloorClipPlaneZ,FloorClipPlaneW,AX,AY,AZ\n0,0,0,0,1,1,1\n0,1,0,0.8,1,1,1\n0,1,0,0.8,1,1,1\n";
    let raw = parse(csv).unwrap();
    let f = raw.floor.unwrap();
    assert_eq!(f.normal, [0.0, 1.0, 0.0]);
    assert!((f.d - 0.8).abs() < 1e-12);
    assert_eq!(raw.joint_names, vec!["A"]);
}

#[test]
fn excel_sep_lines_name_the_delimiter_and_are_not_the_header() {
    let plain = parse(b"time;AX;AY;AZ\n0;1,5;2;3\n1;1;2;3\n").unwrap();
    for c in [
        &b"sep=;\ntime;AX;AY;AZ\n0;1,5;2;3\n1;1;2;3\n"[..],
        b"\xEF\xBB\xBFSEP=; \r\ntime;AX;AY;AZ\r\n0;1,5;2;3\r\n1;1;2;3\r\n",
        // The hint wins over the header's counts (one `;` against three commas in the names).
        b"sep=;\ntime;A,X;A,Y;A,Z\n0;1,5;2;3\n1;1;2;3\n",
    ] {
        assert_eq!(sniff_delimiter(c), b';', "{}", String::from_utf8_lossy(c));
        let raw = parse(c).unwrap();
        assert_eq!(raw.positions, plain.positions);
        assert_eq!(raw.times, plain.times);
        // Rows keep the file's own line numbers, one on from the hint.
        assert_eq!(raw.lines, vec![3, 4], "{}", String::from_utf8_lossy(c));
        assert_eq!(
            raw.metadata.get("csv_decimal").map(String::as_str),
            Some(",")
        );
        check_same(c);
        let recs = records(c).unwrap();
        assert_eq!((recs[0].0, recs[0].1[0].as_str()), (2, "time"));
    }
    assert_eq!(sniff_delimiter(b"sep=\t\ntime\tAX\tAY\tAZ\n"), b'\t');
    assert_eq!(sniff_delimiter(b"sep=,\ntime;AX;AY;AZ\n"), b',');
    // A delimiter the readers do not split on is named, not taken for a header.
    let e = parse(b"sep=|\ntime|AX|AY|AZ\n0|1|2|3\n")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "line 1: the 'sep=' line names '|' as the delimiter; footplant reads files separated by ',', ';' or tabs"
    );
    // Only a first line is a hint: a later one is a row like any other.
    let e = parse(b"time;AX;AY;AZ\nsep=;\n").unwrap_err().to_string();
    assert!(e.contains("line 2"), "{e}");
    assert!(has_header_of_joints(
        b"sep=\t\ntime\tFootLeftX\tFootLeftY\tFootLeftZ\n"
    ));
    assert!(!has_header_of_joints(b"1 0.5 0.5 0.5\n2 0.5 0.5 0.5\n"));
}

#[test]
fn a_crlf_file_notes_its_decimal_comma() {
    // The reader stops after the header's `\r`; the dialect is read from the first data row all the same.
    let raw = parse(b"time;AX;AY;AZ\r\n\r\n# a note\r\n0;1,5;2;3\r\n1;1;2;3\r\n").unwrap();
    assert_eq!(
        raw.metadata.get("csv_decimal").map(String::as_str),
        Some(",")
    );
    let raw = parse(b"time;AX;AY;AZ\r\n0;1.5;2;3\r\n1;1;2;3\r\n").unwrap();
    assert_eq!(raw.metadata.get("csv_decimal"), None);
}
