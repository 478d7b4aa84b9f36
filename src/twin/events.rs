//! Events in flight (`[[events]]`): a Willie that appears, a UE that leaves. The plan was not
//! made for them; the twin flies them. An event takes effect from the first slot whose window
//! [t_n − δt/2, t_n + δt/2] begins at or after it (slot 0's at the mission's start): a slot is
//! judged whole, with the listeners there when it begins.
//!
//! The twin judges every slot in one scene, [`flown_scene`]: the mission's with each Willie
//! that appears as a warden after the scene's own, in the events' order, so that every
//! listener keeps one index through the flight. In slot n the listeners [`absent`] there (UEs
//! gone, Willies yet to appear) are no Willies, and a Bob that has gone receives nothing. A
//! re-plan from slot s plans for the listeners there ([`cast_at`]): the UEs that stay, under
//! their own indices, and every warden there.

use std::borrow::Cow;

use crate::scene::{Event, Happening, Scene};

/// The first slot an event at `at_s` takes effect in (N where it takes none).
pub fn from_slot(scene: &Scene, at_s: f64) -> usize {
    if at_s <= 0.0 {
        return 0;
    }
    let n = (at_s / scene.slot_s + 0.5 - 1e-9).ceil().max(0.0);
    (n as usize).min(scene.slots)
}

/// The listener an event concerns in [`flown_scene`]: the UE that leaves, or the warden that
/// appears.
pub fn listener(scene: &Scene, index: usize) -> usize {
    match scene.events[index].what {
        Happening::UeLeaves { ue } => ue,
        Happening::WillieAppears { .. } => {
            let before = scene.events[..index].iter().filter(|e| matches!(e.what, Happening::WillieAppears { .. }));
            scene.listener_count() + before.count()
        }
    }
}

/// The scene every slot is judged in: the mission's, with every Willie that appears among
/// its wardens (the mission's own where none does).
pub fn flown_scene(scene: &Scene) -> Cow<'_, Scene> {
    let appearing: Vec<_> = scene
        .events
        .iter()
        .filter_map(|e| match e.what {
            Happening::WillieAppears { position_m } => Some(position_m),
            Happening::UeLeaves { .. } => None,
        })
        .collect();
    if appearing.is_empty() {
        return Cow::Borrowed(scene);
    }
    let mut flown = scene.clone();
    flown.wardens.extend(appearing);
    Cow::Owned(flown)
}

/// The listeners of [`flown_scene`] absent from slot `n`: the UEs gone by then and the
/// Willies yet to appear, ascending.
pub fn absent(scene: &Scene, n: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..scene.events.len())
        .filter(|&i| {
            let e: &Event = &scene.events[i];
            let effective = from_slot(scene, e.at_s) <= n;
            match e.what {
                Happening::UeLeaves { .. } => effective,
                Happening::WillieAppears { .. } => !effective,
            }
        })
        .map(|i| listener(scene, i))
        .collect();
    out.sort_unstable();
    out
}

/// Whether UE `ue` stays to the end of the mission.
pub fn stays(scene: &Scene, ue: usize) -> bool {
    !scene.events.iter().any(|e| e.what == Happening::UeLeaves { ue })
}

/// The listeners of slot `first` on: `scene` with only the UEs there (in their order) and
/// every warden there, and each of its UEs' index in the mission. The events stay with the
/// mission (a re-plan plans for what is there, not for what is to come).
pub fn cast_at(scene: &Scene, first: usize) -> (Scene, Vec<usize>) {
    let flown = flown_scene(scene);
    let gone = absent(scene, first);
    let k = scene.ues.len();
    let ues: Vec<usize> = (0..k).filter(|m| !gone.contains(m)).collect();
    let mut cast = scene.clone();
    cast.ues = ues.iter().map(|&m| scene.ues[m]).collect();
    cast.wardens = (k..flown.listener_count()).filter(|m| !gone.contains(m)).map(|m| *flown.listener(m)).collect();
    cast.events = Vec::new();
    (cast, ues)
}
