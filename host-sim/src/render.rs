//! SVG drawings of one episode: the initial state, the final state, and the ego's trace, each on
//! a road with its lanes labelled and a distance axis, and a legend below.
//!
//! Colours follow the paper's figures: the ego truck is green; a surrounding car is coloured from
//! blue (timid) through purple to red (aggressive) by [`DriverParams::aggressiveness`] (where its
//! eight parameters lie between the timid and the aggressive driver, averaged); the exit (exit
//! case) is an orange bar at the end of lane 0. Lane 0 is the rightmost lane, drawn at the bottom.
//! The two state panels show ±350 m around the ego; the trace panel runs from where the ego
//! started to where it ended (or to the exit, if that is farther). Written by hand as plain SVG
//! text, which keeps the host free of a drawing dependency for this one picture.

use std::fmt::Write;

use zerodrive_core::scene::{Drivers, LANES, Scene};
use zerodrive_core::{Case, DriverParams, Params};

use crate::episode::EpisodeResult;

const PX_PER_M: f64 = 1.4;
const LANE_PX: f64 = 22.0;
const WINDOW_M: f64 = 350.0;
/// Left margin: room for the lane labels.
const LEFT: f64 = 124.0;
const RIGHT: f64 = 40.0;
/// Height of a panel's title above and its axis below the road.
const TITLE_H: f64 = 22.0;
const AXIS_H: f64 = 30.0;
const EGO_FILL: &str = "rgb(30,170,60)";

/// A car's fill: blue (timid, 0) to red (aggressive, 1).
fn shade(a: f64) -> String {
    let a = a.clamp(0.0, 1.0);
    format!(
        "rgb({:.0},40,{:.0})",
        220.0 * a + 20.0,
        220.0 * (1.0 - a) + 20.0
    )
}

fn colour(d: &DriverParams) -> String {
    shade(d.aggressiveness() as f64)
}

/// The road of a panel from `top`, its title above and the lane labels on the left.
fn road(svg: &mut String, case: Case, top: f64, width: f64, title: &str) {
    let h = LANES as f64 * LANE_PX;
    let _ = writeln!(
        svg,
        r#"<text x="{LEFT}" y="{:.1}" font-size="13">{title}</text>"#,
        top - 6.0
    );
    let _ = writeln!(
        svg,
        r##"<rect x="{LEFT}" y="{top:.1}" width="{width:.1}" height="{h:.1}" fill="#777"/>"##
    );
    for k in 1..LANES {
        let y = top + k as f64 * LANE_PX;
        let _ = writeln!(
            svg,
            r#"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="white" stroke-dasharray="8,8"/>"#,
            LEFT + width
        );
    }
    for lane in 0..LANES {
        let label = match lane {
            0 if case == Case::Exit => "lane 0 (right, exit)".to_string(),
            0 => "lane 0 (right)".to_string(),
            l if l == LANES - 1 => format!("lane {l} (left)"),
            l => format!("lane {l}"),
        };
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{label}</text>"#,
            LEFT - 5.0,
            lane_y(top, lane as f64) + 3.5
        );
    }
}

/// A distance axis under a road: ticks from `from` to `to` metres every `step`, labelled with
/// `label(value)`, where `sx` maps metres to screen x.
fn axis(
    svg: &mut String,
    y: f64,
    from: f64,
    to: f64,
    step: f64,
    sx: &dyn Fn(f64) -> f64,
    label: &dyn Fn(f64) -> String,
) {
    let _ = writeln!(
        svg,
        r#"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="black" stroke-width="0.8"/>"#,
        sx(from),
        sx(to)
    );
    let mut v = (from / step).ceil() * step;
    while v <= to + 1e-9 {
        let x = sx(v);
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.1}" y1="{y:.1}" x2="{x:.1}" y2="{:.1}" stroke="black" stroke-width="0.8"/><text x="{x:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"#,
            y + 4.0,
            y + 15.0,
            label(v)
        );
        v += step;
    }
}

/// A round tick step giving about `n` ticks over `span` metres.
fn tick_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(1.0);
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// Screen y of lateral position `y` (lanes) on a road drawn from `top`; lane 0 at the bottom.
fn lane_y(top: f64, y: f64) -> f64 {
    top + (LANES as f64 - 0.5 - y) * LANE_PX
}

#[allow(clippy::too_many_arguments)]
fn scene_panel(
    svg: &mut String,
    case: Case,
    top: f64,
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    title: &str,
) {
    let width = 2.0 * WINDOW_M * PX_PER_M;
    road(svg, case, top, width, title);
    let x0 = scene.ego.x as f64;
    let sx = |rel: f64| LEFT + (rel + WINDOW_M) * PX_PER_M;
    if case == Case::Exit {
        let rel = params.x_exit as f64 - x0;
        if rel.abs() <= WINDOW_M {
            exit_bar(svg, top, sx(rel));
        }
    }
    for i in 0..scene.len() {
        let v = scene.vehicle(i);
        let rel = v.x as f64 - x0;
        if rel.abs() > WINDOW_M {
            continue;
        }
        let len = scene.length(i, params) as f64 * PX_PER_M;
        let cx = sx(rel);
        let cy = lane_y(top, v.y() as f64);
        let fill = if i == 0 {
            EGO_FILL.to_string()
        } else {
            colour(&drivers.driver(scene, i, params))
        };
        let _ = writeln!(
            svg,
            r#"<rect x="{:.1}" y="{:.1}" width="{len:.1}" height="{:.1}" fill="{fill}" stroke="black" stroke-width="0.5"/>"#,
            cx - len / 2.0,
            cy - 0.3 * LANE_PX,
            0.6 * LANE_PX
        );
    }
    let road_h = LANES as f64 * LANE_PX;
    axis(
        svg,
        top + road_h + 4.0,
        -WINDOW_M,
        WINDOW_M,
        50.0,
        &sx,
        &|v| {
            if v == 0.0 {
                "ego".to_string()
            } else {
                format!("{v:+.0} m")
            }
        },
    );
}

/// The exit: an orange bar across lane 0 at screen x `x`.
fn exit_bar(svg: &mut String, top: f64, x: f64) {
    let _ = writeln!(
        svg,
        r#"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="orange" stroke-width="4"/>"#,
        lane_y(top, 0.0) - 0.5 * LANE_PX,
        lane_y(top, 0.0) + 0.5 * LANE_PX
    );
}

/// The legend: ego, the colour scale of the cars, the exit.
fn legend(svg: &mut String, case: Case, top: f64) {
    let mut x = LEFT;
    let _ = writeln!(
        svg,
        r#"<rect x="{x:.1}" y="{:.1}" width="22" height="11" fill="{EGO_FILL}" stroke="black" stroke-width="0.5"/><text x="{:.1}" y="{:.1}" font-size="11">ego truck</text>"#,
        top,
        x + 28.0,
        top + 10.0
    );
    x += 110.0;
    let _ = writeln!(
        svg,
        r#"<text x="{x:.1}" y="{:.1}" font-size="11">cars, by driver: timid</text>"#,
        top + 10.0
    );
    x += 122.0;
    for k in 0..10 {
        let _ = writeln!(
            svg,
            r#"<rect x="{:.1}" y="{top:.1}" width="12" height="11" fill="{}"/>"#,
            x + 12.0 * k as f64,
            shade(k as f64 / 9.0)
        );
    }
    x += 126.0;
    let _ = writeln!(
        svg,
        r#"<text x="{x:.1}" y="{:.1}" font-size="11">aggressive (mean position of the 8 driver parameters between the timid and the aggressive driver)</text>"#,
        top + 10.0
    );
    if case == Case::Exit {
        let _ = writeln!(
            svg,
            r#"<line x1="{LEFT}" y1="{:.1}" x2="{LEFT}" y2="{:.1}" stroke="orange" stroke-width="4"/><text x="{:.1}" y="{:.1}" font-size="11">the exit (end of lane 0)</text>"#,
            top + 18.0,
            top + 32.0,
            LEFT + 10.0,
            top + 29.0
        );
    }
}

/// The SVG text of one episode.
pub fn episode_svg(
    case: Case,
    params: &Params,
    initial: &Scene,
    drivers: &Drivers,
    result: &EpisodeResult,
    title: &str,
) -> String {
    let width = 2.0 * WINDOW_M * PX_PER_M;
    let road_h = LANES as f64 * LANE_PX;
    let panel_h = TITLE_H + road_h + AXIS_H;
    let total_w = LEFT + width + RIGHT;
    let total_h = 30.0 + 3.0 * panel_h + 50.0;
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w:.0}" height="{total_h:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{LEFT}" y="18" font-size="15">{title}</text>"#
    );
    let top1 = 30.0 + TITLE_H;
    scene_panel(
        &mut svg,
        case,
        top1,
        initial,
        drivers,
        params,
        "initial state",
    );
    let top2 = top1 + panel_h;
    scene_panel(
        &mut svg,
        case,
        top2,
        &result.final_scene,
        drivers,
        params,
        &format!("final state, after {} steps", result.steps),
    );

    // Trace: from where the ego started to where it ended (or the exit), squeezed into the
    // panel width; the axis is the road's x.
    let top3 = top2 + panel_h;
    let x_from = initial.ego.x as f64;
    let x_last = result.trace.last().map_or(x_from, |r| r.ego.x as f64);
    let mut x_to = x_last;
    if case == Case::Exit {
        x_to = x_to.max(params.x_exit as f64);
    }
    let span = (x_to - x_from).max(1.0);
    road(
        &mut svg,
        case,
        top3,
        width,
        &format!(
            "ego trace: {:.0} m driven in {} steps ({:.1} s)",
            x_last - x_from,
            result.steps,
            result.steps as f64 * params.dt as f64
        ),
    );
    let sx = |x: f64| LEFT + (x - x_from) / span * width;
    if case == Case::Exit {
        exit_bar(&mut svg, top3, sx(params.x_exit as f64));
    }
    let mut points = format!(
        "{:.1},{:.1}",
        sx(x_from),
        lane_y(top3, initial.ego.y() as f64)
    );
    for r in &result.trace {
        let _ = write!(
            points,
            " {:.1},{:.1}",
            sx(r.ego.x as f64),
            lane_y(top3, r.ego.y() as f64)
        );
    }
    let _ = writeln!(
        svg,
        r#"<polyline points="{points}" fill="none" stroke="{EGO_FILL}" stroke-width="2.5"/>"#
    );
    axis(
        &mut svg,
        top3 + road_h + 4.0,
        x_from,
        x_to,
        tick_step(span, 8.0),
        &sx,
        &|v| format!("x = {v:.0} m"),
    );
    legend(&mut svg, case, top3 + panel_h);
    let _ = writeln!(svg, "</svg>");
    svg
}

#[cfg(test)]
mod tests {
    use super::tick_step;

    #[test]
    fn tick_steps_are_round() {
        assert_eq!(tick_step(1000.0, 8.0), 200.0);
        assert_eq!(tick_step(300.0, 8.0), 50.0);
        assert_eq!(tick_step(5.0, 8.0), 1.0);
    }
}
