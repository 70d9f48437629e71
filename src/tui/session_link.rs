//! The console's link to the real live session (`session::live`).

use super::live_view::LiveLink;
use crate::dmp::skill::Skill;
use crate::profile::Profile;

/// Starts a live session for `skill` on the profile's robot and board.
pub fn start(_profile: &Profile, _skill: Skill) -> Result<Box<dyn LiveLink>, String> {
    Err("the live session is not available in this build yet".into())
}
