//! Mouse tests without a terminal: gestures to actions (the table), hit boxes from a real
//! render, clicks on the Strokes canvas, and the half-block picture on the Glyph screen.

use ratatui::crossterm::event::{KeyModifiers, MouseButton, MouseEvent, MouseEventKind};
use ratatui::layout::Rect;
use ratatui::style::Color;

use super::action::{Action, Screen};
use super::app::Modal;
use super::hitbox::{CanvasMap, Hitboxes};
use super::keymap::{MOUSE_BINDINGS, Scope, mouse_help_lines, mouse_lookup};
use super::pictures::Pictures;
use super::tests::{app, render, screen_text};

fn mouse(kind: MouseEventKind, column: u16, row: u16) -> MouseEvent {
    MouseEvent { kind, column, row, modifiers: KeyModifiers::NONE }
}

fn click(column: u16, row: u16) -> MouseEvent {
    mouse(MouseEventKind::Down(MouseButton::Left), column, row)
}

fn hitboxes() -> Hitboxes {
    Hitboxes {
        tabs: vec![(Rect::new(0, 0, 9, 1), Screen::Glyph), (Rect::new(10, 0, 11, 1), Screen::Strokes)],
        strokes_canvas: Some(CanvasMap { inner: Rect::new(1, 2, 20, 10), bounds: [0.0, 0.0, 390.0, 390.0] }),
    }
}

#[test]
fn the_wheel_steps_decisions_and_adjusts_gains() {
    let h = hitboxes();
    let (up, down) = (mouse(MouseEventKind::ScrollUp, 50, 5), mouse(MouseEventKind::ScrollDown, 50, 5));
    assert_eq!(mouse_lookup(&down, Screen::Strokes, &h), Some(Action::Right), "down: next decision");
    assert_eq!(mouse_lookup(&up, Screen::Strokes, &h), Some(Action::Left));
    assert_eq!(mouse_lookup(&up, Screen::Gains, &h), Some(Action::Right), "up: increase the gain");
    assert_eq!(mouse_lookup(&down, Screen::Gains, &h), Some(Action::Left));
    assert_eq!(mouse_lookup(&up, Screen::Live, &h), None, "the wheel does nothing on the live screen");
}

#[test]
fn a_click_on_a_tab_shows_its_screen_on_every_screen() {
    let h = hitboxes();
    for s in Screen::ALL {
        assert_eq!(mouse_lookup(&click(12, 0), s, &h), Some(Action::Show(Screen::Strokes)));
        assert_eq!(mouse_lookup(&click(9, 0), s, &h), None, "the divider between tabs");
    }
}

#[test]
fn a_click_on_the_strokes_canvas_picks_the_image_point_under_it() {
    let h = hitboxes();
    // Cell (1, 2) is the canvas's top-left: dot (0.5, 1.5) of 39×39, 10 px per dot.
    assert_eq!(mouse_lookup(&click(1, 2), Screen::Strokes, &h), Some(Action::Pick([5, 15])));
    assert_eq!(mouse_lookup(&click(0, 2), Screen::Strokes, &h), None, "the border");
    assert_eq!(mouse_lookup(&click(5, 5), Screen::Glyph, &h), None, "only on the strokes screen");
    let moved = mouse(MouseEventKind::Moved, 5, 5);
    assert_eq!(mouse_lookup(&moved, Screen::Strokes, &h), None, "motion is ignored");
    let right = mouse(MouseEventKind::Down(MouseButton::Right), 5, 5);
    assert_eq!(mouse_lookup(&right, Screen::Strokes, &h), None);
}

#[test]
fn no_gesture_is_bound_twice_in_one_scope_and_place() {
    for (i, a) in MOUSE_BINDINGS.iter().enumerate() {
        for b in &MOUSE_BINDINGS[i + 1..] {
            let same = a.gesture == b.gesture && a.scope == b.scope && a.place == b.place;
            assert!(!same, "{:?} {:?} bound to {:?} and {:?}", a.gesture, a.scope, a.action, b.action);
        }
    }
}

#[test]
fn mouse_help_is_generated_from_the_table() {
    for s in Screen::ALL {
        let expected =
            MOUSE_BINDINGS.iter().filter(|b| b.scope == Scope::Global || b.scope == Scope::On(s)).count();
        assert_eq!(mouse_help_lines(s).len(), expected);
    }
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Strokes));
    app.apply(Action::ToggleHelp);
    let text = screen_text(&render(&mut app, 120, 40));
    assert!(text.contains("wheel ↓") && text.contains("click canvas"), "{text}");
    app.mouse = false;
    let text = screen_text(&render(&mut app, 120, 40));
    assert!(!text.contains("click canvas"), "no mouse help without the mouse");
}

#[test]
fn rendered_tab_boxes_cover_their_titles() {
    let (mut app, _) = app();
    let t = render(&mut app, 120, 40);
    let buf = t.backend().buffer();
    assert_eq!(app.hit.tabs.len(), 4);
    for (r, s) in &app.hit.tabs {
        let text: String = (r.x..r.right()).map(|x| buf[(x, r.y)].symbol()).collect();
        assert_eq!(text.trim(), s.title(), "{r:?}");
    }
    // A click in the middle of the "3 Gains" tab goes there.
    let (r, _) = app.hit.tabs[2];
    app.handle_mouse(click(r.x + r.width / 2, r.y));
    assert_eq!(app.screen, Screen::Gains);
}

#[test]
fn clicking_a_stroke_on_the_canvas_selects_it_and_moves_the_cursor_point() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Strokes));
    render(&mut app, 120, 40);
    let map = app.hit.strokes_canvas.expect("the strokes screen drew its canvas");
    let strokes = app.teach.strokes().to_vec();
    assert!(strokes.len() >= 2);
    // The middle point of each stroke, and the cell whose centre is nearest to it.
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    for (k, s) in strokes.iter().enumerate() {
        let target = s.points_px[s.points_px.len() / 2];
        let (col, row) = (map.inner.x..map.inner.right())
            .flat_map(|c| (map.inner.y..map.inner.bottom()).map(move |r| (c, r)))
            .min_by(|a, b| {
                let pa = map.cell_to_px(a.0, a.1).unwrap();
                let pb = map.cell_to_px(b.0, b.1).unwrap();
                d(pa, target).total_cmp(&d(pb, target))
            })
            .unwrap();
        let at = map.cell_to_px(col, row).unwrap();
        // Only strokes that no other stroke comes as close to as the cell's own error.
        let clear = strokes
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .all(|(_, o)| o.points_px.iter().all(|p| d(*p, at) > 2.0 * d(target, at) + 2.0));
        if !clear {
            continue;
        }
        app.handle_mouse(click(col, row));
        assert_eq!(app.teach.selected_stroke(), Some(k), "click at {at:?} near S{}", k + 1);
        let model = app.teach.strokes_model();
        let p = model.point_px.expect("a cursor point");
        assert!(d(p, at) <= d(target, at) + 1e-9, "the cursor point is the nearest to the click");
    }
    // A click on bare paper, far from every stroke, selects nothing new.
    let before = app.teach.selected_stroke();
    app.apply(Action::Pick([-10_000, -10_000]));
    assert_eq!(app.teach.selected_stroke(), before);
    assert!(app.message.as_deref().unwrap_or("").contains("no stroke near"));
}

#[test]
fn the_wheel_on_the_strokes_screen_steps_like_the_arrows() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Strokes));
    render(&mut app, 120, 40);
    let cursor = |app: &super::app::App| app.teach.strokes_model().cursor;
    assert_eq!(cursor(&app), 0);
    app.handle_mouse(mouse(MouseEventKind::ScrollDown, 60, 10));
    app.handle_mouse(mouse(MouseEventKind::ScrollDown, 60, 10));
    assert_eq!(cursor(&app), 2);
    app.handle_mouse(mouse(MouseEventKind::ScrollUp, 60, 10));
    assert_eq!(cursor(&app), 1);
}

#[test]
fn the_mouse_does_nothing_while_a_modal_is_open() {
    let (mut app, _) = app();
    render(&mut app, 120, 40);
    app.apply(Action::ToggleHelp);
    let (r, _) = app.hit.tabs[1];
    app.handle_mouse(click(r.x + 1, r.y));
    assert_eq!(app.screen, Screen::Glyph);
    assert_eq!(app.modal, Some(Modal::Help));
}

#[test]
fn with_half_blocks_the_original_glyph_is_a_grey_picture() {
    let (mut app, _) = app();
    app.pictures = Pictures::with_picker(ratatui_image::picker::Picker::halfblocks());
    let t = render(&mut app, 120, 40);
    let text = screen_text(&t);
    assert!(text.contains("(original, halfblocks)"), "{text}");
    let buf = t.backend().buffer();
    let lum = |c: Color| match c {
        Color::Rgb(r, g, b) => Some((r as u32 + g as u32 + b as u32) / 3),
        _ => None,
    };
    // Half blocks paint two image px per cell, in the cell's foreground and background colours.
    let cells: Vec<u32> = buf.content().iter().filter_map(|c| lum(c.bg)).collect();
    assert!(cells.len() > 2000, "a picture of half blocks: {} cells\n{text}", cells.len());
    assert!(cells.iter().any(|l| *l < 64), "dark ink");
    assert!(cells.iter().any(|l| *l > 192), "light paper");
    // The binary and skeleton views keep the finer braille canvas.
    app.apply(Action::CycleView);
    let text = screen_text(&render(&mut app, 120, 40));
    assert!(text.contains("(binary)") && !text.contains("halfblocks"), "{text}");
    // Without colours half blocks would be blank: braille.
    app.apply(Action::CycleView);
    app.apply(Action::CycleView);
    app.theme.color = false;
    assert!(!screen_text(&render(&mut app, 120, 40)).contains("halfblocks"));
}

#[test]
fn with_a_graphics_protocol_every_view_is_a_picture() {
    let (mut app, _) = app();
    let mut picker = ratatui_image::picker::Picker::halfblocks();
    picker.set_protocol_type(ratatui_image::picker::ProtocolType::Sixel);
    app.pictures = Pictures::with_picker(picker);
    for view in ["original", "binary", "skeleton"] {
        let t = render(&mut app, 120, 40);
        let text = screen_text(&t);
        assert!(text.contains(&format!("({view}, sixel)")), "{text}");
        let sixel = t.backend().buffer().content().iter().any(|c| c.symbol().contains("\x1bP"));
        assert!(sixel, "{view}: no sixel data in the buffer");
        app.apply(Action::CycleView);
    }
}
