//! The paper's figures from a training run and the evaluation results (feature `figures`,
//! plotters): every chart is written as SVG and, when a TrueType font is found, as PNG.
//!
//! Inputs, all produced by commands in the repository:
//! - a run folder of `zerodrive train` (`summary.json` names its case; `evaluations.csv` holds
//!   the evaluations during training; the value map draws the snapshot its `selection.json`
//!   chose — the shipped network — or else `network.safetensors`, the final one);
//! - `results/baselines/<case>-<agent>.json` (`scripts/baselines.sh`), the reference lines;
//! - `results/mcts-<case>-omniscient-n2000.json` (`scripts/eval-belief.sh`), standard MCTS;
//! - `results/sweep/<case>-<agent>-n<n>.json` (`scripts/sweep.sh`), performance against `n`.
//!
//! A missing input leaves its chart out with a note on stderr, never a made-up line.

use crate::Result;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use zerodrive_core::network::{Features, NetworkWeights};
use zerodrive_core::scene::{AccState, Scene, VehicleState};
use zerodrive_core::{Action, Case, GenerativeModel, Preset};

use crate::eval::Summary;

/// One series of points `(x, y, standard error)`.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// The points, in x order.
    pub points: Vec<(f64, f64, f64)>,
}

/// A line chart: series with error bars, horizontal reference lines.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Horizontal reference lines `(label, y)`.
    pub references: Vec<(String, f64)>,
    /// Logarithmic x axis.
    pub log_x: bool,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(127, 127, 127),
];

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A tick label: whole numbers without a decimal point (`50000`, not `50000.0`), others with
/// at most three significant decimals and no trailing zeros.
fn tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) {
        format!("{:.0}", v.round())
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The corner of the plot (upper/lower × left/right) holding the fewest series points and
/// reference lines, for the legend box (a third of the width, two fifths of the height).
fn legend_corner(c: &Chart, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let fx = |x: f64| {
        if c.log_x && x0 > 0.0 {
            (x.ln() - x0.ln()) / (x1.ln() - x0.ln())
        } else {
            (x - x0) / (x1 - x0)
        }
    };
    let fy = |y: f64| (y - y0) / (y1 - y0);
    let mut pts: Vec<(f64, f64)> = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| (fx(p.0), fy(p.1))))
        .collect();
    for &(_, y) in &c.references {
        pts.extend((0..=10).map(|k| (k as f64 / 10.0, fy(y))));
    }
    let count = |right: bool, upper: bool| {
        pts.iter()
            .filter(|&&(x, y)| {
                (if right { x >= 0.66 } else { x <= 0.34 })
                    && (if upper { y >= 0.6 } else { y <= 0.4 })
            })
            .count()
    };
    [
        (SeriesLabelPosition::LowerRight, count(true, false)),
        (SeriesLabelPosition::UpperRight, count(true, true)),
        (SeriesLabelPosition::LowerLeft, count(false, false)),
        (SeriesLabelPosition::UpperLeft, count(false, true)),
    ]
    .into_iter()
    .min_by_key(|&(_, n)| n)
    .map_or(SeriesLabelPosition::LowerRight, |(p, _)| p)
}

fn draw_chart<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Chart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let pts = c.series.iter().flat_map(|s| s.points.iter());
    let xs: Vec<f64> = pts.clone().map(|p| p.0).collect();
    let mut ys: Vec<f64> = pts.flat_map(|p| [p.1 - p.2, p.1 + p.2]).collect();
    ys.extend(c.references.iter().map(|r| r.1));
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (y0, y1) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
        return Err(format!("{}: nothing to plot", c.title).into());
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    // The legend goes in the corner the fewest points and reference lines fall in.
    let legend = legend_corner(c, (x0, x1), (y0, y1));
    let mut b = ChartBuilder::on(&root);
    b.caption(&c.title, ("sans-serif", 20))
        .margin(12)
        .margin_right(36)
        .x_label_area_size(40)
        .y_label_area_size(60);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(c.x_label.as_str())
                .y_desc(c.y_label.as_str())
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .draw()
                .map_err(err)?;
            for (k, (name, y)) in c.references.iter().enumerate() {
                let col = COLOURS[(c.series.len() + k) % COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(
                        [(x0, *y), (x1, *y)],
                        ShapeStyle::from(&col).stroke_width(1),
                    ))
                    .map_err(err)?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], col));
            }
            for (k, s) in c.series.iter().enumerate() {
                let col = COLOURS[k % COLOURS.len()];
                let line = s.points.iter().map(|p| (p.0, p.1));
                chart
                    .draw_series(LineSeries::new(line, col.stroke_width(2)))
                    .map_err(err)?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], col));
                chart
                    .draw_series(s.points.iter().map(|&(x, y, e)| {
                        ErrorBar::new_vertical(x, y - e, y, y + e, col.filled(), 6)
                    }))
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(legend.clone())
                .draw()
                .map_err(err)?;
        }};
    }
    if c.log_x {
        body!(
            b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(err)?
        );
    } else {
        body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?);
    }
    Ok(root.present().map_err(err)?)
}

/// A font for the PNG files: plotters' bitmap backend needs one, the SVGs do not.
fn register_font() -> bool {
    const CANDIDATES: [&str; 3] = [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    ];
    for path in CANDIDATES {
        if let Ok(bytes) = std::fs::read(path) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

fn save_chart(out: &Path, name: &str, chart: &Chart, png: bool) -> Result<Vec<PathBuf>> {
    let svg = out.join(format!("{name}.svg"));
    draw_chart(SVGBackend::new(&svg, (800, 500)).into_drawing_area(), chart)?;
    let mut written = vec![svg];
    if png {
        let p = out.join(format!("{name}.png"));
        draw_chart(
            BitMapBackend::new(&p, (800, 500)).into_drawing_area(),
            chart,
        )?;
        written.push(p);
    }
    Ok(written)
}

/// One row of a run's `evaluations.csv`.
#[derive(Clone, Debug, Default)]
pub struct EvalRow {
    /// Samples when the evaluation ran.
    pub samples: f64,
    /// Belief mode.
    pub belief: String,
    /// Reward per step and its standard error.
    pub reward: (f64, f64),
    /// Mean speed and its standard error.
    pub speed: (f64, f64),
    /// Exit success rate.
    pub success: Option<f64>,
    /// Mean time to the exit over the successful episodes.
    pub exit_time: Option<f64>,
}

/// Parses a run's `evaluations.csv`.
pub fn read_evaluations(path: &Path) -> Result<Vec<EvalRow>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() < 10 {
            return Err(format!("{}: line {}: {} columns", path.display(), k + 1, c.len()).into());
        }
        let f = |i: usize| c[i].parse::<f64>().ok();
        let bad = || format!("{}: line {}: not a number", path.display(), k + 1);
        rows.push(EvalRow {
            samples: f(0).ok_or_else(bad)?,
            belief: c[3].to_string(),
            reward: (f(4).ok_or_else(bad)?, f(5).ok_or_else(bad)?),
            speed: (f(6).ok_or_else(bad)?, f(7).ok_or_else(bad)?),
            success: f(8),
            exit_time: f(9),
        });
    }
    Ok(rows)
}

fn read_summary(path: &Path) -> Option<Summary> {
    Summary::read(path).ok()
}

fn series_by_belief(rows: &[EvalRow], f: impl Fn(&EvalRow) -> Option<(f64, f64)>) -> Vec<Series> {
    let mut beliefs: Vec<&str> = rows.iter().map(|r| r.belief.as_str()).collect();
    beliefs.dedup();
    beliefs.sort();
    beliefs.dedup();
    beliefs
        .into_iter()
        .map(|b| Series {
            name: format!("MCTS/NN ({b})"),
            points: rows
                .iter()
                .filter(|r| r.belief == b)
                .filter_map(|r| f(r).map(|(y, e)| (r.samples, y, e)))
                .collect(),
        })
        .collect()
}

/// The colour of a value `V = t · Q_max`, `t` in [0, 1]: blue (0) through grey to orange (1).
fn value_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (255.0 * t) as u8,
        (80.0 + 100.0 * t) as u8,
        (255.0 * (1.0 - t)) as u8,
    )
}

/// The style and direction `(dx in cells, dy in lanes)` of an action's glyph: an arrow from tail
/// to a dot at its tip. Along the road (towards the exit, i.e. leftwards) for keep and the two
/// ACC changes, told apart by colour; up for a lane change left, down for right.
fn action_glyph(a: Action) -> (ShapeStyle, f64, f64) {
    match a {
        Action::Right => (BLACK.stroke_width(2), 0.0, -0.35),
        Action::Left => (BLACK.stroke_width(2), 0.0, 0.35),
        Action::AccDown => (RED.stroke_width(2), -0.7, 0.0),
        Action::AccUp => (GREEN.stroke_width(2), -0.7, 0.0),
        Action::Keep => (BLACK.stroke_width(2), -0.7, 0.0),
    }
}

/// The learned value map of the exit case: `V` on an empty road over distance to the exit ×
/// lane, with the network's preferred unpruned action as an arrow (the paper's figure), a
/// colour bar for `V` and a key to the arrows.
fn value_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    w: &NetworkWeights,
    preset: Preset,
    title: &str,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let model = GenerativeModel::preset(preset, Case::Exit);
    let p = model.params();
    root.fill(&WHITE).map_err(err)?;
    let (width, height) = root.dim_in_pixel();
    let (top, key) = root.split_vertically(height.saturating_sub(44));
    let (map, bar) = top.split_horizontally(width.saturating_sub(110));
    let lanes = zerodrive_core::scene::LANES;
    let (cols, step) = (40usize, p.x_exit / 40.0);
    let mut chart = ChartBuilder::on(&map)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..p.x_exit as f64, -0.5..(lanes as f64 - 0.5))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("distance to the exit (m)")
        .y_desc("lane (0 = rightmost, the exit lane)")
        .y_labels(lanes as usize)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let mut cells = Vec::new();
    for lane in 0..lanes {
        for k in 0..cols {
            let dist = (k as f32 + 0.5) * step;
            let scene = Scene {
                ego: VehicleState::in_lane(p.x_exit - dist, p.v_des, lane),
                acc: AccState::NORMAL,
                others: Default::default(),
                terminal: false,
            };
            let f = Features::of(&scene, p, Case::Exit);
            let e = w.forward(&f).evaluation(p.q_max());
            let legal = model
                .legal_actions(&scene, &Default::default())
                .unwrap_or_default();
            let best = legal
                .iter()
                .max_by(|a, b| e.prior[a.index()].total_cmp(&e.prior[b.index()]))
                .unwrap_or(Action::Keep);
            cells.push((dist as f64, lane as f64, e.value as f64, best));
        }
    }
    let q = p.q_max() as f64;
    let h = step as f64 / 2.0;
    for &(x, y, v, _) in &cells {
        chart
            .draw_series([Rectangle::new(
                [(x - h, y - 0.5), (x + h, y + 0.5)],
                value_colour(v / q).filled(),
            )])
            .map_err(err)?;
    }
    for &(x, y, _, a) in &cells {
        let (style, dx, dy) = action_glyph(a);
        let dx = dx * step as f64;
        let tip = (x + dx / 2.0, y + dy / 2.0);
        let tail = (x - dx / 2.0, y - dy / 2.0);
        chart
            .draw_series([PathElement::new([tail, tip], style)])
            .map_err(err)?;
        chart
            .draw_series([Circle::new(tip, 2, style.filled())])
            .map_err(err)?;
    }
    // The colour bar: V from 0 to Q_max = 1/(1 − γ), in pixels beside the map's plot area
    // (which spans from below the caption to above the x labels: margin 12 + caption, and
    // margin 12 + the 40-pixel label area).
    let (_, bar_height) = bar.dim_in_pixel();
    let (top, bottom) = (40i32, bar_height as i32 - 52);
    let (left, right) = (12i32, 36i32);
    let bands = 60;
    for k in 0..bands {
        let y = |j: i32| bottom - (bottom - top) * j / bands;
        bar.draw(&Rectangle::new(
            [(left, y(k + 1)), (right, y(k))],
            value_colour((k as f64 + 0.5) / bands as f64).filled(),
        ))
        .map_err(err)?;
    }
    bar.draw(&Rectangle::new([(left, top), (right, bottom)], BLACK))
        .map_err(err)?;
    let font = ("sans-serif", 13).into_font();
    let labels = 4;
    for j in 0..=labels {
        let y = bottom - (bottom - top) * j / labels;
        bar.draw(&PathElement::new([(right, y), (right + 4, y)], BLACK))
            .map_err(err)?;
        let v = q * j as f64 / labels as f64;
        bar.draw(&Text::new(tick(&v), (right + 7, y - 6), font.clone()))
            .map_err(err)?;
    }
    bar.draw(&Text::new("V", (left + 8, top - 22), font))
        .map_err(err)?;
    // The key to the arrows, one sample glyph per action.
    let font = ("sans-serif", 14).into_font();
    let mut x = 60i32;
    let y = 22i32;
    for a in Action::ALL {
        let (style, dx, dy) = action_glyph(a);
        let (dx, dy) = ((dx * 30.0) as i32, (-dy * 40.0) as i32);
        let (tail, tip) = ((x + 15 - dx / 2, y - dy / 2), (x + 15 + dx / 2, y + dy / 2));
        key.draw(&PathElement::new([tail, tip], style))
            .map_err(err)?;
        key.draw(&Circle::new(tip, 2, style.filled()))
            .map_err(err)?;
        let label = match a {
            Action::Keep => "keep",
            Action::AccDown => "ACC down",
            Action::AccUp => "ACC up",
            Action::Left => "lane left",
            Action::Right => "lane right",
        };
        key.draw(&Text::new(label, (x + 36, y - 7), font.clone()))
            .map_err(err)?;
        x += 150;
    }
    key.draw(&Text::new(
        "arrow: the network's most likely allowed action; colour: V (right)",
        (x - 20, y - 7),
        font,
    ))
    .map_err(err)?;
    Ok(root.present().map_err(err)?)
}

/// "Exit case" or "Continuous case", with the model preset named unless it is `paper-text`
/// (the figures of the two presets live in different folders but should not be mistaken).
fn case_title(case: Case, preset: Preset) -> String {
    let name = match case {
        Case::Continuous => "Continuous",
        Case::Exit => "Exit",
    };
    match preset {
        Preset::PaperText => format!("{name} case"),
        p => format!("{name} case ({} model)", p.name()),
    }
}

/// Draws every figure it has inputs for into `out`; returns the files written. The runs name
/// their model preset (the value map is drawn on it); the iteration charts take the preset of
/// the first run, as `results` holds one preset's evaluations.
pub fn make_figures(runs: &[PathBuf], results: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let png = register_font();
    if !png {
        eprintln!("no DejaVuSans.ttf found: writing SVG only");
    }
    let mut written = Vec::new();
    let mut sweep_preset = None;
    let baseline = |case: &str, agent: &str| {
        read_summary(&results.join(format!("baselines/{case}-{agent}.json")))
    };
    let mcts =
        |case: &str| read_summary(&results.join(format!("mcts-{case}-omniscient-n2000.json")));
    for run in runs {
        let summary = crate::training::RunSummary::read(run)?;
        let case = summary.options.case()?;
        let preset = Preset::from_name(&summary.options.model).ok_or_else(|| {
            format!(
                "{}: unknown model {:?} (authors or paper-text)",
                run.display(),
                summary.options.model
            )
        })?;
        sweep_preset.get_or_insert(preset);
        let title = |what: &str| format!("{}: {what}", case_title(case, preset));
        let rows = read_evaluations(&run.join("evaluations.csv"))?;
        let idm_mobil = baseline(case.name(), "idm-mobil");
        match case {
            Case::Continuous => {
                let mut refs = Vec::new();
                for (label, s) in [
                    ("IDM", baseline("continuous", "idm")),
                    ("IDM/MOBIL", idm_mobil.clone()),
                    ("MCTS n = 2000 (omniscient)", mcts("continuous")),
                ] {
                    if let Some(s) = s {
                        refs.push((label.to_string(), s));
                    }
                }
                let chart = Chart {
                    title: title("reward per step during training"),
                    x_label: "training samples".into(),
                    y_label: "mean reward per step".into(),
                    series: series_by_belief(&rows, |r| Some(r.reward)),
                    references: refs
                        .iter()
                        .map(|(l, s)| (l.clone(), s.reward_per_step))
                        .collect(),
                    log_x: false,
                };
                written.extend(save_chart(out, "continuous-reward", &chart, png)?);
                if let Some(base) = &idm_mobil {
                    let v = base.mean_speed;
                    let chart = Chart {
                        title: title("mean speed / IDM/MOBIL's during training"),
                        x_label: "training samples".into(),
                        y_label: "mean speed / IDM/MOBIL's".into(),
                        series: series_by_belief(&rows, |r| Some((r.speed.0 / v, r.speed.1 / v))),
                        references: refs
                            .iter()
                            .map(|(l, s)| (l.clone(), s.mean_speed / v))
                            .collect(),
                        log_x: false,
                    };
                    written.extend(save_chart(out, "continuous-speed", &chart, png)?);
                } else {
                    eprintln!(
                        "no results/baselines/continuous-idm-mobil.json: speed chart left out"
                    );
                }
            }
            Case::Exit => {
                let mut refs = Vec::new();
                for (label, s) in [
                    ("IDM/MOBIL", idm_mobil.clone()),
                    ("exit IDM", baseline("exit", "exit-idm")),
                    ("MCTS n = 2000 (omniscient)", mcts("exit")),
                ] {
                    if let Some(s) = s {
                        refs.push((label.to_string(), s));
                    }
                }
                let chart = Chart {
                    title: title("success rate during training"),
                    x_label: "training samples".into(),
                    y_label: "exit reached in lane 0 (fraction)".into(),
                    series: series_by_belief(&rows, |r| {
                        r.success
                            .map(|p| (p, binomial_stderr(p, summary.options.eval_episodes)))
                    }),
                    references: refs
                        .iter()
                        .filter_map(|(l, s)| s.success_rate.map(|r| (l.clone(), r)))
                        .collect(),
                    log_x: false,
                };
                written.extend(save_chart(out, "exit-success", &chart, png)?);
                if let Some(t) = idm_mobil
                    .as_ref()
                    .and_then(|s| s.mean_exit_time_s.flatten())
                {
                    let chart = Chart {
                        title: title("time to the exit / IDM/MOBIL's during training"),
                        x_label: "training samples".into(),
                        y_label: "mean time to the exit / IDM/MOBIL's".into(),
                        series: series_by_belief(&rows, |r| r.exit_time.map(|x| (x / t, 0.0))),
                        references: refs
                            .iter()
                            .filter_map(|(l, s)| {
                                s.mean_exit_time_s.flatten().map(|x| (l.clone(), x / t))
                            })
                            .collect(),
                        log_x: false,
                    };
                    written.extend(save_chart(out, "exit-time", &chart, png)?);
                }
                // The network that was shipped: the snapshot `zerodrive select` chose, if any.
                let (weights, samples) = match crate::training::select::stored(run) {
                    Some(sel) => (
                        crate::training::select::snapshot_path(run, sel.chosen),
                        sel.chosen,
                    ),
                    None => (run.join("network.safetensors"), summary.samples),
                };
                let (w, _) = crate::weights_io::read(&weights)?;
                // A warm-started run's samples count from its start, not from its initial
                // network's (`train --init`): the title says so.
                let warm = if summary.options.init.is_some() {
                    " after a warm start"
                } else {
                    ""
                };
                let title = title(&format!(
                    "learned V on an empty road ({samples} samples{warm})"
                ));
                let svg = out.join("exit-value-map.svg");
                value_map(
                    SVGBackend::new(&svg, (1200, 420)).into_drawing_area(),
                    &w,
                    preset,
                    &title,
                )?;
                written.push(svg);
                if png {
                    let p = out.join("exit-value-map.png");
                    value_map(
                        BitMapBackend::new(&p, (1200, 420)).into_drawing_area(),
                        &w,
                        preset,
                        &title,
                    )?;
                    written.push(p);
                }
            }
        }
    }
    // Performance against the number of iterations n, for both cases.
    for case in [Case::Continuous, Case::Exit] {
        let mut series = Vec::new();
        for (agent, label) in [("mcts-nn", "MCTS/NN"), ("mcts", "MCTS")] {
            let mut points = Vec::new();
            for n in SWEEP {
                let path = results.join(format!("sweep/{}-{agent}-n{n}.json", case.name()));
                if let Some(s) = read_summary(&path) {
                    let point = match case {
                        Case::Continuous => {
                            let v =
                                baseline("continuous", "idm-mobil").map_or(1.0, |b| b.mean_speed);
                            (n as f64, s.mean_speed / v, s.mean_speed_stderr / v)
                        }
                        Case::Exit => {
                            let p = s.success_rate.unwrap_or(0.0);
                            (n as f64, p, binomial_stderr(p, s.episodes))
                        }
                    };
                    points.push(point);
                }
            }
            if !points.is_empty() {
                series.push(Series {
                    name: label.into(),
                    points,
                });
            }
        }
        if series.is_empty() {
            eprintln!(
                "no results/sweep/{}-*.json: iterations chart left out",
                case.name()
            );
            continue;
        }
        let (y_label, refs) = match case {
            Case::Continuous => ("mean speed / IDM/MOBIL's", vec![]),
            Case::Exit => (
                "exit success (fraction)",
                baseline("exit", "idm-mobil")
                    .and_then(|s| s.success_rate)
                    .map(|r| vec![("IDM/MOBIL".to_string(), r)])
                    .unwrap_or_default(),
            ),
        };
        let chart = Chart {
            title: format!(
                "{}: performance against search iterations n",
                case_title(case, sweep_preset.unwrap_or_default())
            ),
            x_label: "MCTS iterations n".into(),
            y_label: y_label.into(),
            series,
            references: refs,
            log_x: true,
        };
        written.extend(save_chart(
            out,
            &format!("{}-iterations", case.name()),
            &chart,
            png,
        )?);
    }
    Ok(written)
}

/// Standard error of a success fraction `p` over `n` episodes, `√(p(1−p)/n)`.
fn binomial_stderr(p: f64, n: usize) -> f64 {
    (p * (1.0 - p) / n.max(1) as f64).sqrt()
}

/// The iteration counts of the performance-against-n figures (the paper's).
pub const SWEEP: [u32; 8] = [1, 3, 10, 30, 100, 300, 1000, 2000];
