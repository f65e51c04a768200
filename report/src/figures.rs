//! The identification report: SVG plots in the layout of the thesis's
//! figures (speed-lean plot coloured by segment, Fig. 5.14; AIM forces and
//! moments over the lap, Fig. 6.1; drag coefficient against speed per chi
//! group with the Eq. 6.1 fit, Fig. 6.2; the six coefficients against lean
//! with their Appendix B fits, Fig. 6.5) and an `index.html` that shows
//! them with the coefficient table. The SVG is written directly: the
//! figures are scatter and line plots on linear axes, and the browser does
//! the text layout. `report::raster` makes the PNG copies from the same
//! SVG text.

use std::fmt::Write as _;

use identify::representative::Averaging;
use identify::{AimSample, FitReport, Identification};

/// One series of a plot.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Drawn as a line (else as dots).
    pub line: bool,
    /// CSS colour.
    pub colour: &'static str,
}

const PALETTE: [&str; 9] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#17becf",
];

/// Tick positions at 1-2-5 steps covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// An SVG plot of `series`.
pub fn svg_plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let (w, h, ml, mr, mt, mb) = (720.0, 420.0, 70.0, 150.0, 40.0, 50.0);
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |x: f64| ml + (x - x0) / (x1 - x0) * (w - ml - mr);
    let sy = |y: f64| h - mb - (y - y0) / (y1 - y0) * (h - mt - mb);
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = write!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        (ml + w - mr) / 2.0,
        esc(title)
    );
    for t in ticks(x0, x1) {
        let x = sx(t);
        let _ = write!(
            s,
            r##"<line x1="{x:.1}" y1="{mt}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            h - mb,
            h - mb + 16.0,
            fmt(t)
        );
    }
    for t in ticks(y0, y1) {
        let y = sy(t);
        let _ = write!(
            s,
            r##"<line x1="{ml}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            w - mr,
            ml - 6.0,
            y + 4.0,
            fmt(t)
        );
    }
    let _ = write!(
        s,
        r##"<rect x="{ml}" y="{mt}" width="{:.1}" height="{:.1}" fill="none" stroke="#333"/>"##,
        w - ml - mr,
        h - mt - mb
    );
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        (ml + w - mr) / 2.0,
        h - 12.0,
        esc(x_label)
    );
    let _ = write!(
        s,
        r#"<text transform="translate(16,{:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        (mt + h - mb) / 2.0,
        esc(y_label)
    );
    let mut legend = 0;
    for se in series {
        let ok: Vec<&(f64, f64)> = se
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if se.line {
            let d: Vec<String> = ok
                .iter()
                .map(|p| format!("{:.1},{:.1}", sx(p.0), sy(p.1)))
                .collect();
            let _ = write!(
                s,
                r#"<polyline fill="none" stroke="{}" stroke-width="1.6" points="{}"/>"#,
                se.colour,
                d.join(" ")
            );
        } else {
            let _ = write!(s, r#"<g fill="{}" fill-opacity="0.5">"#, se.colour);
            for p in ok {
                let _ = write!(
                    s,
                    r#"<circle cx="{:.1}" cy="{:.1}" r="1.4"/>"#,
                    sx(p.0),
                    sy(p.1)
                );
            }
            s.push_str("</g>");
        }
        // A series without a name shares the legend entry before it (the
        // band's second edge).
        if se.name.is_empty() {
            continue;
        }
        let ly = mt + 14.0 + 18.0 * legend as f64;
        legend += 1;
        let _ = write!(
            s,
            r#"<rect x="{:.1}" y="{:.1}" width="12" height="4" fill="{}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            w - mr + 10.0,
            ly - 6.0,
            se.colour,
            w - mr + 28.0,
            ly,
            esc(&se.name)
        );
    }
    s.push_str("</svg>\n");
    s
}

fn fmt(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        format!("{}", (v * 1e6).round() / 1e6)
    }
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Every `k`-th sample, at most `max` points.
fn thin(s: &[AimSample], max: usize) -> impl Iterator<Item = &AimSample> {
    s.iter().step_by((s.len() / max.max(1)).max(1))
}

/// The fitted curve with its 95 % bands as series: the total band of the
/// error budget (blue, when there is one), the band for correlated
/// residuals (red) and the one for independent residuals (grey) first, so
/// that the curve is drawn over them.
fn fit_series(f: &FitReport, name: String) -> Vec<Series> {
    let edge = |band: &[[f64; 4]], k: usize| band.iter().map(|b| (b[0], b[k])).collect();
    let pair = |band: &[[f64; 4]], label: &str, colour: &'static str| {
        [
            Series {
                name: label.into(),
                points: edge(band, 1),
                line: true,
                colour,
            },
            Series {
                name: String::new(),
                points: edge(band, 3),
                line: true,
                colour,
            },
        ]
    };
    let [c1, c2] = pair(
        &f.band_correlated,
        "95 % band, correlated residuals",
        "#e8a0a0",
    );
    let [i1, i2] = pair(&f.band, "95 % band, independent residuals", "#aaa");
    let mut out = Vec::new();
    if !f.band_total.is_empty() {
        out.extend(pair(
            &f.band_total,
            "95 % total band (error budget)",
            "#8fb3e0",
        ));
    }
    out.extend([
        c1,
        c2,
        i1,
        i2,
        Series {
            name,
            points: edge(&f.band, 2),
            line: true,
            colour: "#000",
        },
    ]);
    out
}

/// The plots as (file name, SVG).
pub fn plots(id: &Identification) -> Vec<(String, String)> {
    let s = &id.samples;
    let mut out = Vec::new();
    // Fig. 5.14: speed against lean coloured by riding segment.
    let groups = ["a1", "a2", "a3", "b1", "b2", "b3", "c1", "c2", "c3"];
    let series: Vec<Series> = groups
        .iter()
        .enumerate()
        .map(|(k, g)| Series {
            name: format!("segment {g}"),
            points: thin(s, 6000)
                .filter(|x| x.group == *g)
                .map(|x| (x.lean_deg, x.v * 3.6))
                .collect(),
            line: false,
            colour: PALETTE[k],
        })
        .collect();
    out.push((
        "speed_lean.svg".into(),
        svg_plot(
            "Speed against lean by riding segment (Fig. 5.14)",
            "lean angle, deg",
            "speed, km/h",
            &series,
        ),
    ));
    // Fig. 6.1: AIM forces and moments over the lap.
    let over = |f: &dyn Fn(&AimSample) -> f64| {
        thin(s, 3000)
            .map(|x| (x.distance, f(x)))
            .collect::<Vec<_>>()
    };
    let lines =
        |names: [&str; 3], value: &dyn Fn(&AimSample) -> [f64; 3], first: usize| -> Vec<Series> {
            (0..3)
                .map(|k| Series {
                    name: names[k].into(),
                    points: over(&|x| value(x)[k]),
                    line: true,
                    colour: PALETTE[first + k],
                })
                .collect()
        };
    let forces = lines(["F_x", "F_y", "F_z"], &|x| x.force_p, 0);
    out.push((
        "aim_forces.svg".into(),
        svg_plot(
            "AIM forces in road-patch axes over the lap (Fig. 6.1)",
            "distance, m",
            "force, N",
            &forces,
        ),
    ));
    let moments = lines(
        ["M_x (roll)", "M_y (pitch)", "M_z (yaw)"],
        &|x| x.moment_p,
        3,
    );
    out.push((
        "aim_moments.svg".into(),
        svg_plot(
            "AIM moments about C1 in road-patch axes over the lap (Fig. 6.1)",
            "distance, m",
            "moment, N m",
            &moments,
        ),
    ));
    // Fig. 6.2: drag against speed per chi group, with the Eq. 6.1 fit.
    let seg: Vec<&AimSample> = s.iter().filter(|x| x.aim_segment).collect();
    let mut series: Vec<Series> = ['a', 'b', 'c']
        .iter()
        .enumerate()
        .map(|(k, g)| Series {
            name: format!("chi group {g}"),
            points: seg
                .iter()
                .filter(|x| x.group.starts_with(*g))
                .map(|x| (x.v, x.c_force[0]))
                .collect(),
            line: false,
            colour: PALETTE[k],
        })
        .collect();
    if let Some(f) = id.fits.iter().find(|f| f.equation == "6.1") {
        series.extend(fit_series(f, "Eq. 6.1 fit".into()));
    }
    out.push((
        "drag_speed.svg".into(),
        svg_plot(
            &format!(
                "Drag coefficient vs speed (Fig. 6.2; fit: |lean| < {} deg)",
                identify::pipeline::EQ_6_1_LEAN_DEG
            ),
            "speed, m/s",
            "c_D (A_x = 1 m^2)",
            &series,
        ),
    ));
    // Fig. 6.5: the six coefficients against lean with their fits, each
    // picked by its name (Appendix B's fit, or the stand-in that replaces a
    // fit the data do not determine: one entry per coefficient).
    for (k, quantity) in identify::pipeline::COEFFICIENTS.iter().enumerate() {
        let Some(f) = id
            .fits
            .iter()
            .find(|f| f.quantity == *quantity && f.against.starts_with("lean"))
        else {
            continue;
        };
        let pts: Vec<(f64, f64)> = seg
            .iter()
            .filter_map(|x| Some((x.lean_deg.to_radians(), x.coefficient(quantity)?)))
            .collect();
        let drawn = f;
        let mut series = vec![Series {
            name: "samples".into(),
            points: pts,
            line: false,
            colour: PALETTE[k],
        }];
        if drawn.failed.is_none() {
            series.extend(fit_series(drawn, format!("Eq. {} fit", drawn.equation)));
        }
        out.push((
            format!("coefficient_{}.svg", f.quantity),
            svg_plot(
                &format!("{} against lean (Fig. 6.5, Eq. {})", f.quantity, f.equation),
                "lean angle, rad",
                &f.quantity,
                &series,
            ),
        ));
    }
    out
}

/// `index.html`: the plots and the coefficient table (Appendix B layout).
pub fn index_html(
    id: &Identification,
    averaging: &Averaging,
    plots: &[(String, String)],
    source: &str,
    warnings: &[String],
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>bike-aim identification</title><style>body{{font-family:sans-serif;max-width:1500px;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}img{{max-width:48%;margin:4px}}</style></head><body>"
    );
    for w in warnings {
        let _ = write!(
            h,
            "<p style=\"color:#b00;font-weight:bold\">Warning: {}</p>",
            esc(w)
        );
    }
    let _ = write!(
        h,
        "<h1>AIM identification</h1><p>Telemetry: {}. Representative lap of {} laps (left out: {}), {} segments per lap; {} samples, {} in the final AIM segment ({}).</p>",
        esc(source),
        averaging.laps_used.len(),
        if averaging.laps_left_out.is_empty() {
            "none".to_string()
        } else {
            esc(&averaging
                .laps_left_out
                .iter()
                .map(|(l, w)| format!("lap {l}: {w}"))
                .collect::<Vec<_>>()
                .join("; "))
        },
        averaging.segments,
        id.samples.len(),
        id.samples.iter().filter(|s| s.aim_segment).count(),
        esc(identify::analysis::AIM_SEGMENT)
    );
    if !id.load_failures.is_empty() {
        let _ = write!(
            h,
            "<p>{} samples left out: the tyre-load solve found no loads (first at t = {:.2} s).</p>",
            id.load_failures.len(),
            id.load_failures[0]
        );
    }
    if !id.capped_loads.is_empty() {
        let _ = write!(
            h,
            "<p>{} samples with a wheel load over {} times the bike's weight, capped there to deflect the tyre (first at t = {:.2} s): data the bike cannot have made.</p>",
            id.capped_loads.len(),
            identify::pipeline::MAX_WHEEL_LOAD_WEIGHTS,
            id.capped_loads[0]
        );
    }
    h.push_str("<h2>Coefficients (Appendix B layout, 95 % bounds)</h2><table><tr><th>quantity</th><th>against</th><th>Eq.</th><th>form</th><th>coefficients (bounds)</th><th>bounds, correlated residuals</th><th>R&sup2;</th><th>samples</th></tr>");
    for f in &id.fits {
        let mut c = match &f.failed {
            Some(why) => vec![format!("no fit: {why}")],
            None => f.coefficient_texts(),
        };
        if let Some(why) = &f.stand_in {
            c.push(format!("(stands in for {})", esc(why)));
        }
        let correlated: Vec<String> = f
            .bounds_correlated
            .iter()
            .map(|(lo, hi)| format!("({lo:.5}, {hi:.5})"))
            .collect();
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td style=\"text-align:left\">{}</td><td style=\"text-align:left\">{}</td><td>{:.4}</td><td>{}</td></tr>",
            esc(&f.quantity),
            esc(&f.against),
            f.equation,
            esc(&f.form),
            c.join("<br>"),
            correlated.join("<br>"),
            f.r2,
            f.samples
        );
    }
    h.push_str("</table><p>Bounds and the grey bands in the figures are 95 % confidence intervals of the coefficients and of each fitted curve, as MATLAB's <code>fit</code> and <code>predint(..., 'functional')</code> give them, for independent residuals. The residuals are correlated from sample to sample; the second bounds and the red bands take that in (Morelli and Klein's correction with Newey-West weights). Neither covers errors common to all samples: the bike's parameters, known only to their tolerances, and the sensors' zeros. The blue band is the total one: the red band and every source of the error budget below, each moved by one standard deviation (first order, sources independent).</p>");
    h.push_str(match (&id.reconstruction, &id.reconstruction_refused) {
        (Some(_), _) => "<p>The chassis' heading and the sensors' zeros come from the trajectory reconstruction (EKF and RTS smoother over the whole log; its zeros, wheel scales and innovation statistics are in coefficients.json, <code>reconstruction</code>), so the lateral balance needs no closure and c_Y is identified.</p>",
        (None, Some(_)) => "<p><b>The trajectory reconstruction was refused</b> (see the warnings above): the closure route was taken, which takes the side force as zero at every sample, so no c_Y curve is reported.</p>",
        (None, None) => "<p>Closure route: the sideslip is solved per sample so that the side force vanishes, so no c_Y curve is reported.</p>",
    });
    budget_tables(&mut h, id);
    h.push_str("<h2>Figures</h2>");
    for (name, _) in plots {
        let _ = write!(h, "<img src=\"{name}\" alt=\"{name}\">");
    }
    h.push_str("</body></html>\n");
    h
}

/// The error budget's tables: per curve at its checkpoints the regression
/// and total half-widths and the largest sources, and the sensitivity
/// table (per source, its half-width of each curve at the middle
/// checkpoint: which parameter to measure better).
fn budget_tables(h: &mut String, id: &Identification) {
    let Some(b) = &id.budget else {
        h.push_str("<p>No error budget was made (--no-budget).</p>");
        return;
    };
    let _ = write!(
        h,
        "<h2>Error budget</h2><p>Tolerances: {}; {} sources. Half-widths are 95 %; a share is the part of the total variance.</p>",
        esc(&b.file),
        b.sources.len()
    );
    for l in &b.left_out {
        let _ = write!(h, "<p>Left out: {}</p>", esc(l));
    }
    h.push_str("<table><tr><th>curve</th><th>at</th><th>value</th><th>regression &plusmn;</th><th>total &plusmn;</th><th>largest sources (half-width, share)</th></tr>");
    for f in id.fits.iter().filter(|f| !f.error_budget.is_empty()) {
        for c in &f.error_budget {
            let top: Vec<String> = c
                .contributions
                .iter()
                .take(4)
                .map(|k| {
                    format!(
                        "{} {:.4} ({:.0} %)",
                        esc(&k.source),
                        k.half_width,
                        100.0 * k.share
                    )
                })
                .collect();
            let _ = write!(
                h,
                "<tr><td>{} (Eq. {})</td><td>{}{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td style=\"text-align:left\">{}</td></tr>",
                esc(&f.quantity),
                esc(&f.equation),
                c.x,
                if c.extrapolated {
                    " (beyond the samples)"
                } else {
                    ""
                },
                c.value,
                c.regression,
                c.total,
                top.join(", ")
            );
        }
    }
    h.push_str("</table><h3>Sensitivity: each source's 95 % half-width at 0.4 rad (Eq. 6.1: 50 m/s)</h3><table><tr><th>source</th><th>sd</th>");
    let curves: Vec<&FitReport> = id
        .fits
        .iter()
        .filter(|f| f.error_budget.len() == 3)
        .collect();
    for f in &curves {
        let _ = write!(h, "<th>{} ({})</th>", esc(&f.quantity), esc(&f.equation));
    }
    h.push_str("</tr>");
    for s in &b.sources {
        let _ = write!(
            h,
            "<tr><td style=\"text-align:left\">{} ({})</td><td>{}</td>",
            esc(&s.name),
            esc(&s.kind),
            esc(&s.written)
        );
        for f in &curves {
            let c = &f.error_budget[1];
            match c.contributions.iter().find(|k| k.source == s.name) {
                Some(k) => {
                    let _ = write!(h, "<td>{:.4} ({:.0} %)</td>", k.half_width, 100.0 * k.share);
                }
                None => h.push_str("<td>-</td>"),
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
}
