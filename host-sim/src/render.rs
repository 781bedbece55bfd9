//! SVG drawings of one episode: the initial state, the final state, and the ego's trace.
//!
//! Colours follow the paper's figures: the ego truck is green; a surrounding car is coloured from
//! blue (timid) through purple to red (aggressive) by [`DriverParams::aggressiveness`]. Written by
//! hand as plain SVG text, which keeps the host free of a drawing dependency for this one picture.

use std::fmt::Write;

use zerodrive_core::scene::{Drivers, LANES, Scene};
use zerodrive_core::{Case, DriverParams, Params};

use crate::episode::EpisodeResult;

const PX_PER_M: f64 = 1.4;
const LANE_PX: f64 = 22.0;
const WINDOW_M: f64 = 350.0;
const MARGIN: f64 = 30.0;

fn colour(d: &DriverParams) -> String {
    let a = d.aggressiveness().clamp(0.0, 1.0) as f64;
    format!(
        "rgb({:.0},40,{:.0})",
        220.0 * a + 20.0,
        220.0 * (1.0 - a) + 20.0
    )
}

fn road(svg: &mut String, top: f64, width: f64, title: &str) {
    let h = LANES as f64 * LANE_PX;
    let _ = writeln!(
        svg,
        r#"<text x="{MARGIN}" y="{:.1}" font-size="13">{title}</text>"#,
        top - 6.0
    );
    let _ = writeln!(
        svg,
        r##"<rect x="{MARGIN}" y="{top:.1}" width="{width:.1}" height="{h:.1}" fill="#777"/>"##
    );
    for k in 1..LANES {
        let y = top + k as f64 * LANE_PX;
        let _ = writeln!(
            svg,
            r#"<line x1="{MARGIN}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="white" stroke-dasharray="8,8"/>"#,
            MARGIN + width
        );
    }
}

/// Screen y of lateral position `y` (lanes) on a road drawn from `top`; lane 0 at the bottom.
fn lane_y(top: f64, y: f64) -> f64 {
    top + (LANES as f64 - 0.5 - y) * LANE_PX
}

fn scene_panel(
    svg: &mut String,
    top: f64,
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    title: &str,
) {
    let width = 2.0 * WINDOW_M * PX_PER_M;
    road(svg, top, width, title);
    let x0 = scene.ego.x as f64;
    for i in 0..scene.len() {
        let v = scene.vehicle(i);
        let rel = v.x as f64 - x0;
        if rel.abs() > WINDOW_M {
            continue;
        }
        let len = scene.length(i, params) as f64 * PX_PER_M;
        let cx = MARGIN + (rel + WINDOW_M) * PX_PER_M;
        let cy = lane_y(top, v.y() as f64);
        let fill = if i == 0 {
            "rgb(30,170,60)".to_string()
        } else {
            colour(&drivers.driver(scene, i))
        };
        let _ = writeln!(
            svg,
            r#"<rect x="{:.1}" y="{:.1}" width="{len:.1}" height="{:.1}" fill="{fill}" stroke="black" stroke-width="0.5"/>"#,
            cx - len / 2.0,
            cy - 0.3 * LANE_PX,
            0.6 * LANE_PX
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
    let total_w = width + 2.0 * MARGIN;
    let total_h = 3.0 * (road_h + 45.0) + 40.0;
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w:.0}" height="{total_h:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{MARGIN}" y="18" font-size="15">{title}</text>"#
    );
    let top1 = 45.0;
    scene_panel(
        &mut svg,
        top1,
        initial,
        drivers,
        params,
        "initial state (ego ±350 m)",
    );
    let top2 = top1 + road_h + 45.0;
    scene_panel(
        &mut svg,
        top2,
        &result.final_scene,
        drivers,
        params,
        "final state (ego ±350 m)",
    );

    // Trace: the whole episode squeezed into the panel width.
    let top3 = top2 + road_h + 45.0;
    let x_end = result.trace.last().map_or(1.0, |r| r.ego.x as f64).max(1.0);
    let x_span = if case == Case::Exit {
        x_end.max(params.x_exit as f64)
    } else {
        x_end
    };
    road(
        &mut svg,
        top3,
        width,
        &format!("ego trace over {:.0} m ({} steps)", x_span, result.steps),
    );
    let sx = |x: f64| MARGIN + x / x_span * width;
    if case == Case::Exit {
        let x = sx(params.x_exit as f64);
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="orange" stroke-width="3"/>"#,
            lane_y(top3, 0.0) - 0.5 * LANE_PX,
            lane_y(top3, 0.0) + 0.5 * LANE_PX
        );
    }
    let mut points = format!("{:.1},{:.1}", sx(0.0), lane_y(top3, initial.ego.y() as f64));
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
        r#"<polyline points="{points}" fill="none" stroke="rgb(30,170,60)" stroke-width="2.5"/>"#
    );
    let _ = writeln!(svg, "</svg>");
    svg
}
