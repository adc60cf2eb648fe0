//! What the viewer's keys mean, as pure functions of the keys: the
//! actions a key press starts, and the direction the fly camera moves in
//! for the keys held down. The event loop only forwards keys here, so every
//! mapping is unit-tested without a window.

use std::collections::HashSet;

use glam::Vec3;
use winit::keyboard::KeyCode;

/// What a key press does (keys held down for movement are not actions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Tab or F1.
    TogglePanel,
    /// F11.
    ToggleFullscreen,
    /// F12.
    Screenshot,
    /// Esc: a borderless fullscreen window has no close button.
    Quit,
    /// Space: stop or restart time.
    TogglePause,
    /// R: back to the scene's own camera.
    ResetCamera,
    /// X: the error view (FLIP against a converged reference) on or off.
    ErrorView,
    /// Ctrl+S: the scene as tuned, to a new file.
    SaveScene,
}

impl Action {
    /// Whether the key still acts while a text field of the panel has the
    /// keyboard (the others are the text's).
    pub fn while_typing(self) -> bool {
        matches!(
            self,
            Action::TogglePanel | Action::ToggleFullscreen | Action::Screenshot
        )
    }
}

/// The action of a key press (`ctrl`: with Control held), or `None` for
/// a key that is held (movement) or means nothing.
pub fn action(code: KeyCode, ctrl: bool) -> Option<Action> {
    Some(match code {
        KeyCode::KeyS if ctrl => Action::SaveScene,
        KeyCode::Tab | KeyCode::F1 => Action::TogglePanel,
        KeyCode::F11 => Action::ToggleFullscreen,
        KeyCode::F12 => Action::Screenshot,
        KeyCode::Escape => Action::Quit,
        KeyCode::Space => Action::TogglePause,
        KeyCode::KeyR => Action::ResetCamera,
        KeyCode::KeyX => Action::ErrorView,
        _ => return None,
    })
}

/// The fly camera's movement keys: (key, axis, sign), the axes being
/// (right, up, forward) of the view.
pub const MOVES: [(KeyCode, usize, f32); 6] = [
    (KeyCode::KeyD, 0, 1.0),
    (KeyCode::KeyA, 0, -1.0),
    (KeyCode::KeyE, 1, 1.0),
    (KeyCode::KeyQ, 1, -1.0),
    (KeyCode::KeyW, 2, 1.0),
    (KeyCode::KeyS, 2, -1.0),
];

/// The fly camera's direction for the keys held, as (right, up, forward)
/// in -1..1 (opposite keys cancel).
pub fn fly_axes(held: &HashSet<KeyCode>) -> Vec3 {
    let mut v = Vec3::ZERO;
    for (key, axis, sign) in MOVES {
        if held.contains(&key) {
            v[axis] += sign;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::motion::View;
    use crate::view::camera::{Camera, Mode};

    #[test]
    fn every_key_has_its_action() {
        let table = [
            (KeyCode::Tab, Action::TogglePanel),
            (KeyCode::F1, Action::TogglePanel),
            (KeyCode::F11, Action::ToggleFullscreen),
            (KeyCode::F12, Action::Screenshot),
            (KeyCode::Escape, Action::Quit),
            (KeyCode::Space, Action::TogglePause),
            (KeyCode::KeyR, Action::ResetCamera),
            (KeyCode::KeyX, Action::ErrorView),
        ];
        for (key, want) in table {
            assert_eq!(action(key, false), Some(want), "{key:?}");
        }
        // Movement keys are held, not actions; other keys do nothing.
        for (key, _, _) in MOVES {
            assert_eq!(action(key, false), None, "{key:?}");
        }
        assert_eq!(action(KeyCode::KeyZ, false), None);
        // S moves back; with Control it saves.
        assert_eq!(action(KeyCode::KeyS, true), Some(Action::SaveScene));
        assert_eq!(action(KeyCode::KeyR, true), Some(Action::ResetCamera));
        // While typing only the panel, fullscreen and screenshot keys act.
        let typing: Vec<Action> = table
            .iter()
            .map(|(_, a)| *a)
            .filter(|a| a.while_typing())
            .collect();
        assert_eq!(
            typing,
            [
                Action::TogglePanel,
                Action::TogglePanel,
                Action::ToggleFullscreen,
                Action::Screenshot
            ]
        );
    }

    /// Each movement key, held alone for one second, moves the eye along
    /// the view's own axes: W forward, S back, D right, A left, E up, Q
    /// down; checked for a view along -Z and for one turned and tilted.
    #[test]
    fn each_movement_key_moves_the_eye_its_way() {
        let views = [
            View::look_at(glam::DVec3::ZERO, glam::DVec3::new(0.0, 0.0, -1.0), 90.0),
            View::look_at(
                glam::DVec3::new(1.0, 2.0, 3.0),
                glam::DVec3::new(4.0, 1.0, 3.5),
                60.0,
            ),
        ];
        for scene in views {
            let right = scene.forward.cross(Vec3::Y).normalize();
            let axes = [right, Vec3::Y, scene.forward];
            for (key, axis, sign) in MOVES {
                let mut c = Camera::new();
                c.take_over(Mode::Fly, &scene);
                let held = HashSet::from([key]);
                c.fly(fly_axes(&held), 1.0);
                let moved = (c.eye - scene.eye).as_vec3();
                let want = axes[axis] * sign * c.speed;
                assert!(
                    (moved - want).length() < 1e-4,
                    "{key:?}: moved {moved:?}, wanted {want:?}"
                );
            }
        }
    }

    #[test]
    fn opposite_keys_cancel_and_others_combine() {
        let held = HashSet::from([KeyCode::KeyW, KeyCode::KeyS, KeyCode::KeyD]);
        assert_eq!(fly_axes(&held), Vec3::new(1.0, 0.0, 0.0));
        let held = HashSet::from([KeyCode::KeyW, KeyCode::KeyE]);
        assert_eq!(fly_axes(&held), Vec3::new(0.0, 1.0, 1.0));
        assert_eq!(fly_axes(&HashSet::new()), Vec3::ZERO);
    }
}
