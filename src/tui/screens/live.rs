//! Live screen: board pose and tracking, arm state, the character being written with the pen
//! trace, errors, control rate and jitter, safety state and the log.

use std::collections::VecDeque;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};

use super::{split_body, text_box};
use crate::tui::live_view::LiveSnapshot;
use crate::tui::theme::Theme;
use crate::tui::widgets::canvas::{self, View};

/// Draws the live screen.
pub fn draw(f: &mut Frame, area: Rect, s: &LiveSnapshot, log: &VecDeque<String>, t: &Theme) {
    let [left, right] = split_body(area);
    let pts = s.plan_mm.iter().flatten().copied();
    let mut view = View::new(canvas::fit_bounds(pts, 0.1));
    for (i, p) in s.plan_mm.iter().enumerate() {
        view.stroke(p, t.ink(), Some(format!("{}", i + 1)));
    }
    for (i, p) in s.trace_mm.iter().enumerate() {
        view.stroke(p, t.stroke(i), None);
    }
    let title = if s.stroke.1 == 0 {
        " board (mm) ".to_string()
    } else {
        format!(" board (mm): stroke {}/{} ", (s.stroke.0 + 1).min(s.stroke.1), s.stroke.1)
    };
    canvas::draw(f, left, &title, &view, t.dim());

    let state_h = 11 + s.report.len() as u16;
    let [state_area, log_area] =
        Layout::vertical([Constraint::Length(state_h), Constraint::Min(3)]).areas(right);
    let state_style = if s.state.starts_with("Stopped") {
        t.error()
    } else if s.state.starts_with("Holding") {
        t.warn()
    } else if s.armed {
        t.alarm()
    } else {
        t.ok()
    };
    let pose = match s.board_xy_theta {
        Some([x, y, th]) => format!("x {x:8.2} mm  y {y:8.2} mm  θ {th:7.2}°"),
        None => "no estimate".into(),
    };
    let joints = match s.joints_deg {
        Some(j) => j.iter().map(|v| format!("{v:7.2}")).collect::<Vec<_>>().join(" "),
        None => "-".into(),
    };
    let truth = s.error_truth_mm.map(|e| format!("{e:6.3} mm")).unwrap_or_else(|| "n/a".into());
    let lines = vec![
        Line::from(vec![
            Span::raw("safety    "),
            Span::styled(
                format!(" {} ", if s.state.is_empty() { "Disarmed" } else { &s.state }),
                state_style,
            ),
        ]),
        Line::raw(format!("board     {pose}")),
        Line::raw(format!("tracking  {}  age {:6.1} ms", s.tracking, s.board_age_ms)),
        Line::raw(format!("arm       {}", s.arm_state)),
        Line::raw(format!("joints °  {joints}")),
        Line::raw(format!("pen error {:6.3} mm  rms {:6.3} mm (to the plan)", s.error_plan_mm, s.rms_mm)),
        Line::raw(format!("board est {truth} from the truth (sim)")),
        Line::raw(format!("control   {:7.2} Hz   jitter p99 {:6.3} ms", s.rate_hz, s.jitter_p99_ms)),
        Line::raw(""),
        Line::styled("a arm  p pause  r resume  x abort  Space/Ctrl-C STOP", t.dim()),
    ];
    let mut lines = lines;
    for r in &s.report {
        lines.push(Line::styled(r.clone(), t.ok()));
    }
    text_box(f, state_area, " session ", lines, t);
    let n = log_area.height.saturating_sub(2) as usize;
    let lines: Vec<Line> = log.iter().rev().take(n).rev().map(|l| Line::raw(l.clone())).collect();
    text_box(f, log_area, " log ", lines, t);
}
