//! The billet's surfaces in a frame: the leading-face polyline and the boundary polygon.

use ecap_scene::{Frame, Surfaces, Vec2};

/// Current positions of the points `idx` (indices that are out of range are skipped).
pub fn positions(frame: &Frame, idx: &[u32]) -> Vec<Vec2> {
    idx.iter().filter_map(|&i| frame.points.position.get(i as usize).copied()).collect()
}

/// The leading face (the material of the initial lower face) as a polyline in the current
/// state, ordered from the outer wall's end to the inner wall's end (SPEC §5.1).
pub fn leading_face(frame: &Frame, surfaces: &Surfaces) -> Vec<Vec2> {
    positions(frame, &surfaces.leading_face)
}

/// The deformed billet outline: the reference perimeter's points at their current
/// positions, a closed counter-clockwise loop.
pub fn boundary(frame: &Frame, surfaces: &Surfaces) -> Vec<Vec2> {
    positions(frame, &surfaces.boundary)
}
