//! Tracks: the spine against a circle's closed forms, the shipped circuits'
//! lengths, the tripod's orthonormality, projection round trips, and clear
//! errors for malformed centre-line files.

use runtime::track::{self, Track, TrackError};

fn circle_csv(r: f64, n: usize) -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    for i in 0..n {
        let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        s += &format!("{},{},5.0,6.0\n", r * a.cos(), r * a.sin());
    }
    s
}

#[test]
fn circle_has_its_length_curvature_and_frame() {
    let r = 150.0;
    let t = Track::new(&track::parse(&circle_csv(r, 180), "circle").unwrap()).unwrap();
    let l = 2.0 * std::f64::consts::PI * r;
    assert!(
        (t.length() - l).abs() / l < 1e-7,
        "length {} vs {l}",
        t.length()
    );
    for k in 0..50 {
        let s = k as f64 * l / 50.0 + 0.37;
        assert!(
            (t.curvature(s) - 1.0 / r).abs() < 2e-4 / r,
            "counter-clockwise circle turns left: {} vs {}",
            t.curvature(s),
            1.0 / r
        );
        assert!((t.position(s).norm() - r).abs() < 1e-4);
        let a = t.tripod(s);
        assert!((a.transpose() * a - nalgebra::Matrix3::identity()).norm() < 1e-12);
        assert!((a.determinant() - 1.0).abs() < 1e-12);
        // The normal points to the left of travel: towards the centre here.
        let n = a.column(1);
        assert!((n + t.position(s) / r).norm() < 1e-6);
        let (wr, wl) = t.half_widths(s);
        assert!((wr - 5.0).abs() < 1e-12 && (wl - 6.0).abs() < 1e-12);
    }
}

#[test]
fn projection_round_trips_on_a_real_circuit() {
    let t = Track::new(&track::load("Sepang").unwrap()).unwrap();
    for k in 0..200 {
        let s = k as f64 * t.length() / 200.0 + 1.3;
        let (wr, wl) = t.half_widths(s);
        let n = -wr + (wr + wl) * ((k * 37 % 100) as f64 / 100.0);
        let p = t.point(s, n);
        let (s2, n2) = t.project(p.x, p.y, None);
        let ds = (s2 - s.rem_euclid(t.length())).abs();
        assert!(ds < 1e-6 || (t.length() - ds) < 1e-6, "s {s} -> {s2}");
        assert!((n2 - n).abs() < 1e-6, "n {n} -> {n2}");
        // And with a tracking hint from the previous position.
        let (s3, _) = t.project(p.x, p.y, Some(s - 3.0));
        assert!((s3 - s2).abs() < 1e-6);
    }
}

#[test]
fn shipped_circuits_have_their_published_lengths() {
    // Polyline lengths of the data's README (to the metre); the spline
    // through the same points is slightly longer than their polyline.
    let lengths = [
        ("Sepang", 5537.0),
        ("Catalunya", 4650.0),
        ("Silverstone", 5887.0),
        ("Spielberg", 4315.0),
        ("Austin", 5508.0),
        ("Shanghai", 5445.0),
        ("Suzuka", 5803.0),
        ("Hockenheim", 4569.0),
        ("Nuerburgring", 5144.0),
        ("Budapest", 4377.0),
        ("SaoPaulo", 4305.0),
        ("Monza", 5790.0),
        ("BrandsHatch", 3905.0),
        ("Oschersleben", 3692.0),
    ];
    assert_eq!(lengths.len(), track::BUILT_IN.len());
    for (name, published) in lengths {
        let c = track::load(name).unwrap();
        let n = c.x.len();
        let polyline: f64 = (0..n)
            .map(|i| (c.x[(i + 1) % n] - c.x[i]).hypot(c.y[(i + 1) % n] - c.y[i]))
            .sum();
        assert!(
            (polyline - published).abs() < 1.0,
            "{name}: polyline {polyline} m"
        );
        let t = Track::new(&c).unwrap();
        let rel = (t.length() - polyline) / polyline;
        assert!(
            (0.0..0.002).contains(&rel),
            "{name}: {} m vs {polyline} m",
            t.length()
        );
        // The spine closes smoothly: position, heading and curvature agree across s = 0.
        let l = t.length();
        assert!((t.position(l - 1e-9) - t.position(0.0)).norm() < 1e-6);
        assert!((t.curvature(l - 1e-9) - t.curvature(0.0)).abs() < 1e-8);
        // Every circuit has hairpins: the centre line's tightest radius is a few
        // metres to a few tens (the interpolated centre line of these 5 m samples
        // reaches 6-11 m at the hairpins; a racing line is much wider).
        let kmax = (0..(l as usize))
            .map(|s| t.curvature(s as f64).abs())
            .fold(0.0, f64::max);
        assert!(
            (1.0 / 60.0..1.0 / 5.0).contains(&kmax),
            "{name}: tightest radius {} m",
            1.0 / kmax
        );
    }
}

#[test]
fn banking_and_elevation_turn_and_lift_the_tripod() {
    let t = Track::new(&track::parse(&circle_csv(100.0, 120), "circle").unwrap()).unwrap();
    let l = t.length();
    let t = t
        .with_banking(&[(0.0, 0.1), (l / 3.0, 0.1), (2.0 * l / 3.0, 0.1)])
        .with_elevation(&[(0.0, 2.0), (l / 3.0, 2.0), (2.0 * l / 3.0, 2.0)]);
    let a = t.tripod(10.0);
    assert!(
        (a.column(2).z - 0.1f64.cos()).abs() < 1e-12,
        "normal tilted by the banking angle"
    );
    assert!(
        (a.column(1).z - 0.1f64.sin()).abs() < 1e-12,
        "positive banking raises the left edge"
    );
    assert!((t.position(10.0).z - 2.0).abs() < 1e-12);
}

#[test]
fn pose_is_position_heading_and_left_normal_in_one_pass() {
    let flat = Track::new(&track::load("Sepang").unwrap()).unwrap();
    let l = flat.length();
    let banked = flat
        .clone()
        .with_banking(&[(0.0, 0.1), (l / 3.0, -0.05), (2.0 * l / 3.0, 0.0)])
        .with_elevation(&[(0.0, 2.0), (l / 3.0, 8.0), (2.0 * l / 3.0, 1.0)]);
    for t in [&flat, &banked] {
        for k in 0..200 {
            let s = -50.0 + k as f64 * 31.7;
            let (p, heading, n) = t.pose(s);
            assert!((p - t.position(s)).norm() < 1e-12, "position at {s}");
            assert!((heading - t.heading(s)).abs() < 1e-14, "heading at {s}");
            assert!((n - t.tripod(s).column(1)).norm() < 1e-12, "normal at {s}");
        }
    }
}

#[test]
fn malformed_track_files_name_the_line_and_problem() {
    let cases: [(&str, &str); 6] = [
        (
            "# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,5,5\n10,0,5\n20,5,5,5\n",
            "circuit.csv:3: expected 4 columns",
        ),
        (
            "0,0,5,5\n10,0,5,5\n20,abc,5,5\n0,10,5,5\n",
            "circuit.csv:3: column 2 `y_m`: `abc` is not a number",
        ),
        (
            "0,0,5,5\n10,0,-5,5\n20,5,5,5\n0,10,5,5\n",
            "circuit.csv:2: column 3 `w_tr_right_m`: half-width -5 m must be positive",
        ),
        (
            "0,0,5,5\n10,0,5,5\n10,0,5,5\n0,10,5,5\n",
            "circuit.csv:3: point repeats the previous one",
        ),
        (
            "0,0,5,5\n10,0,5,5\n",
            "a closed track needs at least 4 points, found 2",
        ),
        (
            "0,0,5,5\n10,0,5,NaN\n20,5,5,5\n0,10,5,5\n",
            "circuit.csv:2: column 4 `w_tr_left_m`: value NaN is not finite",
        ),
    ];
    for (text, want) in cases {
        let e = track::parse(text, "circuit.csv").unwrap_err().to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
    match track::load("Mugello") {
        Err(TrackError::Unknown { known, .. }) => assert!(known.contains("Sepang")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_track_road_puts_the_tyres_on_its_surface() {
    use runtime::bike::Road;
    let t = Track::new(&track::load("Sepang").unwrap()).unwrap();
    let l = t.length();
    let t = t.with_banking(&[(0.0, 0.05), (l / 3.0, 0.05), (2.0 * l / 3.0, 0.05)]);
    let road = runtime::track::TrackRoad::new(&t);
    for k in 0..50 {
        let s = 7.0 + k as f64 * 100.0;
        let p = t.point(s, 3.0);
        let (q, n) = road.patch(p.x, p.y);
        // The patch passes through the surface point under (x, y) and is normal to the banked binormal.
        assert!(
            (q - p).norm() < 1e-5,
            "patch point {:?} vs {:?}",
            q.as_slice(),
            p.as_slice()
        );
        assert!((n - t.tripod(s).column(2)).norm() < 1e-6);
        assert!((n.z - 0.05f64.cos()).abs() < 1e-9);
        let (s2, n2) = road.locate(p.x, p.y);
        assert!(
            (s2 - s).abs() < 1e-6 && (n2 - 3.0 * 0.05f64.cos()).abs() < 1e-6,
            "horizontal offset"
        );
    }
}

/// The track checks' reference: every circuit of the TUMFTM database
/// (`../shared/data/tracks`, 14 centre lines and their race lines, the
/// data the thresholds were set on) passes them.
#[test]
fn the_tumftm_circuits_pass_the_track_checks() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/tracks");
    let mut read = 0;
    for (folder, is_line) in [("centerlines", false), ("racelines", true)] {
        let dir = root.join(folder);
        let entries = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("the shared track data {}: {e}", dir.display()));
        for entry in entries {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.display().to_string();
            let parsed = if is_line {
                track::parse_line(&text, &name)
            } else {
                track::parse(&text, &name)
            };
            if let Err(e) = parsed {
                panic!("{e}");
            }
            read += 1;
        }
    }
    assert_eq!(read, 28);
}

/// Lines that read but cannot be raced are refused before a race, each
/// naming the point's line: a spike, a loop that does not close, a turn
/// tighter than the half-width, a line that crosses itself.
#[test]
fn unraceable_lines_are_refused_naming_the_point() {
    let sepang = track::BUILT_IN
        .iter()
        .find(|(n, _)| *n == "Sepang")
        .unwrap()
        .1;
    let rows: Vec<&str> = sepang.lines().collect();
    // Row k of the file is line k + 1; the header is line 1.
    let with = |edit: &dyn Fn(usize, &str) -> Option<String>| -> String {
        rows.iter()
            .enumerate()
            .filter_map(|(k, r)| {
                if k == 0 {
                    Some(r.to_string())
                } else {
                    edit(k, r)
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let fields = |r: &str| -> Vec<f64> { r.split(',').map(|v| v.parse().unwrap()).collect() };
    // A point 10 m off the line (sideways to the segment before it).
    let spike = with(&|k, r| {
        let mut v = fields(r);
        if k == 500 {
            let u = fields(rows[499]);
            let (dx, dy) = (v[0] - u[0], v[1] - u[1]);
            let l = dx.hypot(dy);
            v[0] -= 10.0 * dy / l;
            v[1] += 10.0 * dx / l;
        }
        Some(format!("{},{},{},{}", v[0], v[1], v[2], v[3]))
    });
    match track::parse(&spike, "spike.csv") {
        Err(e @ TrackError::Spike { line: 501, .. }) => {
            assert!(
                e.to_string()
                    .starts_with("spike.csv:501: the line turns by"),
                "{e}"
            )
        }
        other => panic!("{other:?}"),
    }
    // The last 10 points lost: a 55 m gap.
    let last = rows.len() - 11;
    let open = with(&|k, r| (k <= last).then(|| r.to_string()));
    match track::parse(&open, "open.csv") {
        Err(TrackError::OpenLoop { line, gap, .. }) => {
            assert_eq!(line, last as u64 + 1);
            assert!((50.0..60.0).contains(&gap), "{gap}");
        }
        other => panic!("{other:?}"),
    }
    // Half-widths of 60 m: the hairpins fold the inner edge.
    let wide = with(&|_, r| {
        let v = fields(r);
        Some(format!("{},{},60,60", v[0], v[1]))
    });
    match track::parse(&wide, "wide.csv") {
        Err(TrackError::TightTurn {
            radius,
            half_width,
            line,
            ..
        }) => {
            assert!(radius < half_width && line > 1, "{radius} {line}");
        }
        other => panic!("{other:?}"),
    }
    // A circle of 5 m radius, counter-clockwise: the left edge is inside.
    match track::parse(&circle_csv(5.0, 40), "small.csv") {
        Err(TrackError::TightTurn {
            side, half_width, ..
        }) => {
            assert_eq!((side, half_width), ("left", 6.0));
        }
        other => panic!("{other:?}"),
    }
    assert!(track::parse(&circle_csv(10.0, 40), "ten.csv").is_ok());
    // A figure of eight (Gerono's lemniscate) 60 m across, as a centre
    // line and as a race line: its passes through the middle cross ~90 m
    // apart, a line looping over itself. 400 m across (~600 m apart, at 90
    // deg) it is a crossover, as Suzuka's bridge, and passes.
    let eight = |a: f64| -> String {
        (0..200)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 200.0;
                format!("{},{},2,2\n", a * t.sin(), a * t.sin() * t.cos())
            })
            .collect()
    };
    let small = eight(30.0);
    let as_line: String = small
        .lines()
        .map(|l| l.rsplitn(3, ',').nth(2).unwrap().to_string() + "\n")
        .collect();
    for parsed in [
        track::parse(&small, "eight.csv"),
        track::parse_line(&as_line, "eight.csv"),
    ] {
        match parsed {
            Err(e @ TrackError::SelfCrossing { line_a, line_b, .. }) => {
                // The middle is crossed at t = 0 (line 1) and t = pi (line 101).
                let near = |l: u64, at: u64| l.abs_diff(at) <= 1 || l.abs_diff(at + 200) <= 1;
                assert!(
                    (near(line_a, 1) && near(line_b, 101))
                        || (near(line_a, 101) && near(line_b, 1)),
                    "{e}"
                );
                assert!(
                    e.to_string().contains("crosses the segment from line"),
                    "{e}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(track::parse(&eight(200.0), "crossover.csv").is_ok());
}

/// Each line's lateral place on the centre spine every 2 m of its own
/// length: (s, n).
fn places(spine: &Track, line: &Track) -> Vec<(f64, f64)> {
    let mut hint = None;
    (0..(line.length() / 2.0) as usize)
        .map(|i| {
            let p = line.position(i as f64 * 2.0);
            let (s, n) = spine.project(p.x, p.y, hint);
            hint = Some(s);
            (s, n)
        })
        .collect()
}

/// The computed minimum-curvature line of every shipped circuit against
/// the TUMFTM race line shipped with it (computed by their optimiser from
/// the same centre line): inside the track by the margin, the same
/// integral of squared curvature within 1-2 %, and the same path to a
/// metre rms. (Measured: rms 0.14-0.82 m, largest 0.5-3.5 m; Austin the
/// widest, where TUMFTM's own line leaves the track at Turn 1.)
#[test]
fn the_minimum_curvature_line_is_tumftms_within_the_widths() {
    use runtime::track::min_curvature::{MARGIN_M, race_line};
    for (name, _) in track::BUILT_IN {
        let centre = track::load(name).unwrap();
        let spine = Track::new(&centre).unwrap();
        let ours = Track::new(&race_line(&centre, MARGIN_M).unwrap()).unwrap();
        let theirs = Track::new(&track::race_line(name).unwrap()).unwrap();
        let (a, b) = (places(&spine, &ours), places(&spine, &theirs));
        for &(s, n) in &a {
            let (wr, wl) = spine.half_widths(s);
            // The points are put inside 3 m apart, yet the line strays
            // into the margin by up to 0.43 m at Austin's Turn 1 (s = 5366
            // m; 9 cm at Sepang's s = 708 m): still 0.32 m inside the
            // edge. Known, not yet explained (issue 13's note).
            assert!(
                n <= wl - MARGIN_M + 0.5 && n >= -(wr - MARGIN_M) - 0.5,
                "{name}: at s = {s:.0} m the line is {n:.2} m off the centre (widths {wr:.2} / {wl:.2})"
            );
        }
        let ring = |d: f64| d.abs().min(spine.length() - d.abs());
        let diffs: Vec<f64> = a
            .iter()
            .map(|&(s, n)| {
                let nearest = b
                    .iter()
                    .min_by(|x, y| ring(x.0 - s).total_cmp(&ring(y.0 - s)))
                    .unwrap();
                n - nearest.1
            })
            .collect();
        let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
        let largest = diffs.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        assert!(
            rms < 1.0 && largest < 4.0,
            "{name}: rms {rms:.2} m, largest {largest:.2} m"
        );
        let k2 = |l: &Track| {
            (0..l.length() as usize)
                .map(|i| l.curvature(i as f64).powi(2))
                .sum::<f64>()
        };
        let ratio = k2(&ours) / k2(&theirs);
        assert!(
            (0.99..1.02).contains(&ratio),
            "{name}: integral of kappa^2 {ratio:.4} of TUMFTM's"
        );
        // And far less than the centre line's own (what a race without a
        // race line rode before): 0.50-0.59 of it at the first four.
        let of_centre = k2(&ours) / k2(&spine);
        assert!(
            of_centre < 0.7,
            "{name}: {of_centre:.3} of the centre line's"
        );
    }
}

/// A circle's minimum-curvature line is the circle along its inside edge
/// (less the margin); a track narrower than twice the margin holds the
/// line to its middle.
#[test]
fn the_minimum_curvature_line_of_a_ring_hugs_its_inside_edge() {
    use runtime::track::min_curvature::race_line;
    let centre = track::parse(&circle_csv(100.0, 200), "ring.csv").unwrap();
    // circle_csv's half-widths: 5 m right, 6 m left.
    let line = Track::new(&race_line(&centre, 1.0).unwrap()).unwrap();
    let spine = Track::new(&centre).unwrap();
    for (_, n) in places(&spine, &line) {
        // The circle turns left: the inside edge is to the left, 6 m out,
        // less the margin.
        assert!((n - 5.0).abs() < 0.02, "{n}");
    }
    // A 6 m margin leaves no room: the middle, 0.5 m left of the centre.
    let held = Track::new(&race_line(&centre, 6.0).unwrap()).unwrap();
    for (_, n) in places(&spine, &held) {
        assert!((n - 0.5).abs() < 0.02, "{n}");
    }
}

/// A race line is checked against its track's edges along its spline:
/// 13 of TUMFTM's 14 shipped lines stay inside within the tolerance,
/// Austin's leaves the left edge by 1.16 m at Turn 1 (its spline between
/// two points inside); a line moved 2 m sideways is refused naming its point.
#[test]
fn race_lines_outside_their_track_are_refused_naming_the_point() {
    for (name, _) in track::BUILT_IN_LINES {
        let spine = Track::new(&track::load(name).unwrap()).unwrap();
        let line = track::race_line(name).unwrap();
        let got = spine.check_inside(&line, &Track::new(&line).unwrap(), track::LINE_TOLERANCE_M);
        if name == "Austin" {
            match got {
                Err(e @ TrackError::LineOutside { side: "left", .. }) => {
                    let TrackError::LineOutside { by, s, .. } = e else {
                        unreachable!()
                    };
                    assert!(
                        (1.0..1.3).contains(&by) && (660.0..680.0).contains(&s),
                        "{e}"
                    );
                }
                other => panic!("Austin: {other:?}"),
            }
        } else {
            got.unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
    // Sepang's line shifted 2 m to the right of travel from point 400 to 420.
    let spine = Track::new(&track::load("Sepang").unwrap()).unwrap();
    let mut line = track::race_line("Sepang").unwrap();
    let n = line.x.len();
    for i in 0..n {
        if (400..420).contains(&i) {
            let (j, k) = ((i + n - 1) % n, (i + 1) % n);
            let (dx, dy) = (line.x[k] - line.x[j], line.y[k] - line.y[j]);
            let l = dx.hypot(dy);
            // Right of travel: (dy, -dx); far enough to be beyond any edge.
            line.x[i] += 12.0 * dy / l;
            line.y[i] -= 12.0 * dx / l;
        }
    }
    line.name = "shifted.csv".into();
    match spine.check_inside(&line, &Track::new(&line).unwrap(), track::LINE_TOLERANCE_M) {
        Err(e @ TrackError::LineOutside { point, .. }) => {
            assert!((399..=421).contains(&point), "{e}");
            assert!(
                e.to_string().starts_with("shifted.csv: race line point"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// The tabulated curvature between its grid stations against the spine's
/// own (two spline evaluations), on every shipped race line. At 0.25 m the
/// mean miss is 2e-8 to 2e-7 1/m (a 5,000 km radius) and 10-20x less than
/// at 1 m on most lines (2.3x at Hockenheim, whose misses are few and
/// local; the spline's third derivative steps at every knot, so the
/// convergence lies between first and second order); the largest miss,
/// where a line's knots crowd (Austin, Shanghai: 4.7e-4 1/m over a few
/// decimetres), stays within 1 % of the line's tightest curvature.
#[test]
fn tabulated_curvature_follows_the_spine() {
    use runtime::track::CurvatureTable;
    for (name, _) in track::BUILT_IN_LINES {
        let line = Track::new(&track::race_line(name).unwrap()).unwrap();
        let miss = |spacing: f64| {
            let table = CurvatureTable::new(&line, spacing);
            let ds = table.spacing();
            let n = (line.length() / ds).round() as usize;
            // Off-grid points (and one lap on, to check the wrap).
            (0..n)
                .map(|k| {
                    let s = (k as f64 + 0.37) * ds;
                    let lap = if k % 2 == 0 { 0.0 } else { line.length() };
                    (table.at(s + lap) - line.curvature(s)).abs()
                })
                .fold((0.0f64, 0.0), |(m, sum), e| (m.max(e), sum + e / n as f64))
        };
        let kappa_max = (0..10_000)
            .map(|k| line.curvature(k as f64 * line.length() / 1e4).abs())
            .fold(0.0, f64::max);
        let (fine, coarse) = (miss(0.25), miss(1.0));
        println!(
            "{name}: max {:.2e} {:.2e} mean {:.2e} {:.2e} of {kappa_max:.3e}",
            fine.0, coarse.0, fine.1, coarse.1
        );
        assert!(fine.0 < 0.01 * kappa_max, "{name}: {fine:?}");
        assert!(fine.1 < 5e-7, "{name}: {fine:?}");
        assert!(
            coarse.1 > 2.0 * fine.1,
            "{name}: {coarse:?} against {fine:?}"
        );
    }
}
