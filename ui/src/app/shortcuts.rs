//! The keyboard: this frame's shortcuts as intents.

use crate::document::{Brush, Edit};
use crate::intent::Intent;
use crate::state::{Action, Tool, UiState};
use egui::{Key, KeyboardShortcut, Modifiers};

/// The intents of this frame's keys. Command shortcuts are consumed even when `blocked`
/// (a prompt or an export is shown), so a prompt's text field never receives them; the
/// single keys wait while a text field has the keyboard.
/// `layers`: the selected layer and how many there are, when a document is open. The layer
/// keys follow image editors: Ctrl+Shift+N new layer, Ctrl+J duplicate, Ctrl+] / Ctrl+[
/// move up / down, Alt+] / Alt+[ select the layer above / below, Ctrl+Delete delete.
pub fn shortcuts(
    ctx: &egui::Context,
    look: &UiState,
    blocked: bool,
    layers: Option<(usize, usize)>,
) -> Vec<Intent> {
    let has_doc = layers.is_some();
    let cmd = Modifiers::COMMAND;
    let sc = |m: Modifiers, k: Key| KeyboardShortcut::new(m, k);
    let (redo, redo_y, undo, save_as, save, export, open, close) = ctx.input_mut(|i| {
        (
            i.consume_shortcut(&sc(cmd | Modifiers::SHIFT, Key::Z)),
            i.consume_shortcut(&sc(cmd, Key::Y)),
            i.consume_shortcut(&sc(cmd, Key::Z)),
            i.consume_shortcut(&sc(cmd | Modifiers::SHIFT, Key::S)),
            i.consume_shortcut(&sc(cmd, Key::S)),
            i.consume_shortcut(&sc(cmd, Key::E)),
            i.consume_shortcut(&sc(cmd, Key::O)),
            i.consume_shortcut(&sc(cmd, Key::W)),
        )
    });
    let alt = Modifiers::ALT;
    let (new_layer, duplicate, raise, lower, above, below, delete) = ctx.input_mut(|i| {
        (
            i.consume_shortcut(&sc(cmd | Modifiers::SHIFT, Key::N)),
            i.consume_shortcut(&sc(cmd, Key::J)),
            i.consume_shortcut(&sc(cmd, Key::CloseBracket)),
            i.consume_shortcut(&sc(cmd, Key::OpenBracket)),
            i.consume_shortcut(&sc(alt, Key::CloseBracket)),
            i.consume_shortcut(&sc(alt, Key::OpenBracket)),
            i.consume_shortcut(&sc(cmd, Key::Delete)),
        )
    });
    let mut intents = Vec::new();
    if blocked {
        return intents;
    }
    let typing = ctx.egui_wants_keyboard_input();
    if let (Some((sel, n)), false) = (layers, typing) {
        if new_layer {
            intents.push(Edit::AddLayer.into());
        }
        if duplicate {
            intents.push(Edit::DuplicateLayer.into());
        }
        if raise && sel > 0 {
            intents.push(Edit::MoveLayer(sel - 1).into());
        }
        if lower && sel + 1 < n {
            intents.push(Edit::MoveLayer(sel + 1).into());
        }
        if above && sel > 0 {
            intents.push(Edit::SelectLayer(sel - 1).into());
        }
        if below && sel + 1 < n {
            intents.push(Edit::SelectLayer(sel + 1).into());
        }
        if delete {
            intents.push(Edit::DeleteLayer.into());
        }
    }
    if !typing {
        if redo || redo_y {
            intents.push(Intent::Redo);
        } else if undo {
            intents.push(Intent::Undo);
        }
    }
    if save_as {
        intents.push(Intent::SaveAs);
    } else if save {
        intents.push(Intent::Save);
    }
    if export {
        intents.push(Intent::Export);
    }
    if open {
        intents.push(Intent::Request(Action::OpenDialog));
    }
    if close && has_doc {
        intents.push(Intent::Request(Action::Close));
    }
    // A command may bring up a prompt: no single key goes with it.
    if typing || !intents.is_empty() {
        return intents;
    }
    let pressed = |k| ctx.input(|i| i.key_pressed(k) && i.modifiers.is_none());
    for (k, t) in [
        (Key::B, Tool::Brush),
        (Key::E, Tool::Eraser),
        (Key::Q, Tool::Quad),
        (Key::H, Tool::Pan),
    ] {
        if pressed(k) {
            intents.push(Intent::SetTool(t));
        }
    }
    let mut radius = look.brush.radius;
    if pressed(Key::OpenBracket) {
        radius = (radius / 1.2).max(0.5);
    }
    if pressed(Key::CloseBracket) {
        radius = (radius * 1.2).min(2000.0);
    }
    if radius != look.brush.radius {
        intents.push(Intent::SetBrush(Brush {
            radius,
            ..look.brush
        }));
    }
    if pressed(Key::Escape) {
        intents.push(Intent::CancelPlacing);
    }
    if pressed(Key::F) {
        intents.push(Intent::Fit);
    }
    if pressed(Key::Num1) {
        intents.push(Intent::OneToOne);
    }
    if pressed(Key::O) {
        intents.push(Intent::SetOverlay {
            show: !look.show_overlay,
            opacity: look.overlay_opacity,
        });
    }
    intents
}
