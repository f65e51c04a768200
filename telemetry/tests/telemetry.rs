//! Telemetry CSV: round trip through the writer, unit conversion from a
//! units row, a channel map for another naming scheme, and one clear error
//! per failure kind naming the channel, the line and the problem.

use telemetry::{self, ChannelMap, Telemetry, TelemetryError};

const REQ: [&str; 4] = ["Time", "vWhF", "aLean", "xSuspF"];

fn sample() -> Telemetry {
    Telemetry {
        names: REQ.iter().map(|s| s.to_string()).collect(),
        units: vec!["s".into(), "km/h".into(), "deg".into(), "mm".into()],
        columns: vec![
            vec![0.0, 0.01, 0.02, 0.03],
            vec![100.0, 101.5, 103.0, 104.2],
            vec![-10.0, -12.5, -15.0, -17.25],
            vec![30.0, 31.0, 32.5, 33.0],
        ],
    }
}

#[test]
fn written_telemetry_reads_back_with_its_units_row() {
    let t = sample();
    let mut buf = Vec::new();
    t.write_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with("Time,vWhF,aLean,xSuspF\ns,km/h,deg,mm\n"));
    let back = telemetry::read_csv(&text, "t.csv", &ChannelMap::default(), &REQ).unwrap();
    assert_eq!(back, t);
}

#[test]
fn units_are_converted_and_other_names_mapped() {
    let text = "t,speed_front,lean,fork\nms,m/s,rad,m\n0,27.7778,0.1,0.03\n10,28.0,0.2,0.031\n";
    let map = ChannelMap::from_toml(
        "[channels]\nTime = \"t\"\nvWhF = \"speed_front\"\naLean = \"lean\"\nxSuspF = \"fork\"\n",
        "map.toml",
    )
    .unwrap();
    let t = telemetry::read_csv(text, "logger.csv", &map, &REQ).unwrap();
    assert!((t.column("Time").unwrap()[1] - 0.01).abs() < 1e-15);
    assert!((t.column("vWhF").unwrap()[0] - 100.0).abs() < 1e-3);
    assert!((t.column("aLean").unwrap()[1] - 0.2f64.to_degrees()).abs() < 1e-12);
    assert!((t.column("xSuspF").unwrap()[0] - 30.0).abs() < 1e-12);
    assert!(matches!(
        ChannelMap::from_toml("[channels]\nspeed = \"x\"\n", "m.toml"),
        Err(TelemetryError::Format { .. })
    ));
}

#[test]
fn each_failure_kind_names_channel_line_and_problem() {
    let h = "Time,vWhF,aLean,xSuspF\ns,km/h,deg,mm\n";
    let cases: [(String, &str); 7] = [
        (
            "Time,vWhF,xSuspF\n0,1,2\n".into(),
            "t.csv: missing channel aLean",
        ),
        (
            format!("{h}0,100,1,30\n0.01,101,1\n"),
            "t.csv:4: 3 fields, the header has 4",
        ),
        (
            "Time,vWhF,aLean,xSuspF\ns,furlong/fortnight,deg,mm\n0,1,1,1\n".into(),
            "t.csv:2: column 2, channel vWhF: unit `furlong/fortnight` cannot be converted to `km/h`",
        ),
        (
            format!("{h}0,100,1,30\n0.01,fast,1,30\n"),
            "t.csv:4: channel vWhF: `fast` is not a number",
        ),
        (
            format!("{h}0,100,1,30\n0.01,100,NaN,30\n"),
            "t.csv:4: channel aLean: `NaN` is not finite",
        ),
        (
            format!("{h}0,100,1,30\n0.01,100,1,30\n0.02,100,1,30\n0.5,100,1,30\n"),
            "t.csv:6: channel Time: gap of 0.48 s after 0.02 s",
        ),
        (
            format!("{h}0,100,1,30\n0.01,100,95,30\n"),
            "t.csv:4: channel aLean: 95 deg is outside the plausible range -80 .. 80 deg",
        ),
    ];
    for (text, want) in cases {
        let e = telemetry::read_csv(&text, "t.csv", &ChannelMap::default(), &REQ)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
    let e = telemetry::read_csv(
        "Time,vWhF,aLean,xSuspF\n0.5,1,1,1\n0.2,1,1,1\n",
        "t.csv",
        &ChannelMap::default(),
        &REQ,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("t.csv:3: channel Time: 0.2 s goes back before the previous 0.5 s"),
        "{e}"
    );
}

/// A long file is parsed in two halves on two threads: rows, values and the
/// line numbers of errors are those of the file, the first error in file
/// order wins, and a multi-byte character at the split does not break it.
#[test]
fn a_long_file_reads_in_order_with_file_line_numbers() {
    let row = |k: usize, v: &str| format!("{},{v},1,30\n", k as f64 * 0.01);
    let file = |bad: &[(usize, &str)]| {
        let mut t = String::from("Time,vWhF,aLean,xSuspF\ns,km/h,deg,mm\n");
        for k in 0..2000 {
            let line = k + 3;
            let v = bad
                .iter()
                .find(|(l, _)| *l == line)
                .map_or(format!("{}", 100 + k % 7), |(_, v)| v.to_string());
            t.push_str(&row(k, &v));
        }
        t
    };
    let tel = telemetry::read_csv(&file(&[]), "t.csv", &ChannelMap::default(), &REQ).unwrap();
    let v = tel.column("vWhF").unwrap();
    assert_eq!(v.len(), 2000);
    assert!(
        v.iter()
            .enumerate()
            .all(|(k, x)| (x - (100 + k % 7) as f64).abs() < 1e-12)
    );
    let t = tel.column("Time").unwrap();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    let err = |bad: &[(usize, &str)]| {
        telemetry::read_csv(&file(bad), "t.csv", &ChannelMap::default(), &REQ)
            .unwrap_err()
            .to_string()
    };
    // Second half, with a non-ASCII text.
    let e = err(&[(1900, "f\u{e4}st")]);
    assert!(
        e.contains("t.csv:1900: channel vWhF: `f\u{e4}st` is not a number"),
        "{e}"
    );
    // Both halves: the earlier one is reported.
    let e = err(&[(120, "x"), (1900, "y")]);
    assert!(e.contains("t.csv:120:"), "{e}");
    // Non-ASCII characters around the middle of the file are not a split point.
    let e = err(&[
        (1000, "\u{b0}\u{b0}\u{b0}\u{b0}\u{b0}"),
        (1001, "\u{b0}\u{b0}\u{b0}"),
    ]);
    assert!(e.contains("t.csv:1000:"), "{e}");
}

#[test]
fn table_5_1_has_its_twenty_channels_with_units() {
    let names: Vec<&str> = telemetry::channels::TABLE_5_1
        .iter()
        .map(|c| c.name)
        .collect();
    assert_eq!(names.len(), 20);
    for n in [
        "Time",
        "NTime",
        "NLap",
        "vWhF",
        "vWhR",
        "aLean",
        "cWheelFn",
        "cWheelRn",
        "xSuspF",
        "xSuspR",
        "TPMS_FrontPres",
        "TPMS_RearPres",
        "TEng",
        "nEngine720",
        "MRiderTrq",
        "rThrottle1",
        "pBrakeF",
        "pBrakeR",
        "aSteer",
        "X2_Pub_LastID",
    ] {
        assert!(names.contains(&n), "{n}");
    }
    assert_eq!(
        telemetry::channels::convert(2861.0, "U/min", "rpm"),
        Some(2861.0)
    );
    assert!((telemetry::channels::convert(20.0, "degC", "K").unwrap() - 293.15).abs() < 1e-12);
    assert_eq!(telemetry::channels::convert(1.0, "bar", "km/h"), None);
    // Units as loggers spell them (MoTeC, AiM, RaceChrono exports).
    let near = |v: f64, from: &str, to: &str, want: f64| {
        let got = telemetry::channels::convert(v, from, to)
            .unwrap_or_else(|| panic!("{from} -> {to} not converted"));
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{from}: {got} vs {want}"
        );
    };
    near(1.0, "G", "m/s^2", 9.80665);
    near(1.0, "g", "m/s^2", 9.80665);
    near(2.0, "N.m", "N m", 2.0);
    near(2.0, "Nm", "N m", 2.0);
    near(20.0, "C", "degC", 20.0);
    near(20.0, "°C", "K", 293.15);
    near(68.0, "F", "degC", 20.0);
    near(1.0, "°", "rad", std::f64::consts::PI / 180.0);
    near(1.0, "ft/s", "m/s", 0.3048);
    near(100.0, "mph", "km/h", 160.9344);
    near(100.0, "kph", "km/h", 100.0);
    near(100.0, "KPH", "km/h", 100.0);
    near(1.0, "psi", "bar", 0.06894757293168361);
    near(250.0, "kPa", "bar", 2.5);
    near(1000.0, "mbar", "bar", 1.0);
    near(1000.0, "ms", "s", 1.0);
    near(9.81, "m/s²", "m/s^2", 9.81);
    near(90.0, "deg/sec", "deg/s", 90.0);
    assert_eq!(telemetry::channels::convert(1.0, "G", "km/h"), None);
    assert_eq!(telemetry::channels::convert(1.0, "furlong", "m"), None);
}

/// The four channels of these tests.
const FOUR: [&str; 4] = ["Time", "vWhF", "aLean", "xSuspF"];

#[test]
fn delimiters_decimal_commas_encodings_and_crlf_are_read() {
    let read = |t: &str| telemetry::read_csv(t, "t.csv", &ChannelMap::default(), &FOUR);
    let plain =
        read("Time,vWhF,aLean,xSuspF\ns,km/h,deg,mm\n0,100.5,1,30\n0.01,101,2,31\n").unwrap();
    // Semicolons with decimal commas (a European spreadsheet), tabs.
    let semi =
        read("Time;vWhF;aLean;xSuspF\ns;km/h;deg;mm\n0;100,5;1;30\n0,01;101;2;31\n").unwrap();
    let tab =
        read("Time\tvWhF\taLean\txSuspF\ns\tkm/h\tdeg\tmm\n0\t100.5\t1\t30\n0.01\t101\t2\t31\n")
            .unwrap();
    assert_eq!(semi, plain);
    assert_eq!(tab, plain);
    // CRLF: the same values, and errors on the right line.
    let crlf = "Time,vWhF,aLean,xSuspF\r\ns,km/h,deg,mm\r\n0,100.5,1,30\r\n0.01,101,2,31\r\n";
    assert_eq!(read(crlf).unwrap(), plain);
    let bad = crlf.replace("0.01,101", "0.01,fast");
    assert_eq!(
        read(&bad).unwrap_err().to_string(),
        "t.csv:4: channel vWhF: `fast` is not a number"
    );
    // A Latin-1 degree sign and a UTF-8 byte-order mark decode.
    let mut latin1 = b"Time,vWhF,aLean,xSuspF\ns,km/h,".to_vec();
    latin1.push(0xB0);
    latin1.extend_from_slice(b",mm\n0,100.5,1,30\n0.01,101,2,31\n");
    let (text, enc) = telemetry::text::decode(latin1);
    assert_eq!(enc, telemetry::text::Encoding::Latin1);
    assert_eq!(read(&text).unwrap(), plain);
    let mut bom = vec![0xEF, 0xBB, 0xBF];
    bom.extend_from_slice(b"Time,vWhF,aLean,xSuspF\ns,km/h,deg,mm\n0,100.5,1,30\n0.01,101,2,31\n");
    let (text, enc) = telemetry::text::decode(bom);
    assert_eq!(enc, telemetry::text::Encoding::Utf8);
    assert_eq!(read(&text).unwrap(), plain);
}

#[test]
fn duplicated_and_miscased_columns_are_named() {
    let read = |t: &str| telemetry::read_csv(t, "t.csv", &ChannelMap::default(), &FOUR);
    let e = read("Time,vWhF,aLean,xSuspF,vWhF\n0,1,1,1,2\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "t.csv:1: column `vWhF` appears twice (columns 2 and 5)"
    );
    let e = read("time,vwhf,aLean,xSuspF\n0,1,1,1\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Time (the file has `time`: names are case-sensitive; map it with --map)")
            && e.contains("vWhF (the file has `vwhf`"),
        "{e}"
    );
}

#[test]
fn the_inventory_lists_columns_units_rate_duration_and_laps() {
    let text = "Time;vWhF;NLap;Oil\ns;km/h;#;degC\n0;100,5;1;90\n0,01;101;1;91\n0,02;102;2;\n";
    let inv = telemetry::inventory::inventory(text, "t.csv").unwrap();
    assert_eq!((inv.delimiter, inv.decimal_comma, inv.rows), (';', true, 3));
    let names: Vec<&str> = inv.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Time", "vWhF", "NLap", "Oil"]);
    assert_eq!(inv.columns[1].unit, "km/h");
    assert_eq!(inv.columns[1].range, (100.5, 102.0));
    assert!(inv.columns[1].known.is_some() && inv.columns[3].known.is_none());
    assert_eq!(inv.columns[3].numbers, 2, "the empty field is not a number");
    let (duration, rate) = inv.time.unwrap();
    assert!((duration - 0.02).abs() < 1e-12 && (rate - 100.0).abs() < 1e-6);
    assert_eq!(inv.laps, Some(2));
    // A short row names its line.
    let e = telemetry::inventory::inventory("Time,vWhF\ns,km/h\n0,1\n0.01\n", "t.csv").unwrap_err();
    assert_eq!(e.to_string(), "t.csv:4: 1 fields, the header has 2");
}

/// The fast path for rows without quotes and the csv reader's path (taken
/// when any field is quoted) read the same messy file to the same values
/// and report the same errors at the same lines: CRLF line ends, empty
/// lines in both halves, exponents, blanks, a sign, numbers beyond the
/// exact fast range, and an unused column.
#[test]
fn rows_without_quotes_read_as_the_csv_reader_reads_them() {
    let mut text = String::from("Time,note,vWhF,aLean,xSuspF\r\ns,,km/h,deg,mm\r\n");
    let n = 400;
    for i in 0..n {
        let lean = match i % 5 {
            0 => format!("-{}.{:03}", i % 50, i),
            1 => format!("{}e-1", i % 400),
            2 => format!(" {}.5 ", i % 60),
            3 => format!("+{}", i % 60),
            _ => "12.34567890123456789".to_string(),
        };
        text.push_str(&format!(
            "{},{i}.0,{}.{},{lean},31.25\r\n",
            i as f64 / 100.0,
            100 + i % 250,
            i % 10
        ));
        if i == 57 || i == 301 {
            text.push_str("\r\n");
        }
    }
    let quote = |t: &str| t.replacen(",3.0,", ",\"3.0\",", 1);
    let quoted = quote(&text);
    let map = ChannelMap::default();
    let plain = telemetry::read_csv(&text, "t.csv", &map, &REQ).unwrap();
    let csv = telemetry::read_csv(&quoted, "t.csv", &map, &REQ).unwrap();
    assert_eq!(plain.columns[0].len(), n);
    for (a, b) in plain.columns.iter().zip(&csv.columns) {
        let bits = |c: &Vec<f64>| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a), bits(b));
    }
    assert_eq!(plain.column("aLean").unwrap()[0], 0.0);
    assert_eq!(plain.column("aLean").unwrap()[1], 0.1);
    // A bad value and a short row in the second half: the same line
    // (header 2 lines, empty lines after rows 57 and 301).
    for (from, to, want) in [
        (",350.0,200.0,", ",350.0,200.0x,", "t.csv:355:"),
        (",350.0,200.0,", ",350.0,", "t.csv:355:"),
        (",20.0,120.0,", ",20.0,120.0,1,2,", "t.csv:23:"),
    ] {
        let bad = text.replacen(from, to, 1);
        let e1 = telemetry::read_csv(&bad, "t.csv", &map, &REQ)
            .unwrap_err()
            .to_string();
        let e2 = telemetry::read_csv(&quote(&bad), "t.csv", &map, &REQ)
            .unwrap_err()
            .to_string();
        assert_eq!(e1, e2);
        assert!(e1.contains(want), "{e1}");
    }
}
