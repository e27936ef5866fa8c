//! The shelf's geometry: frames and rectangles ([`frame`]), the path
//! region Π(X) of Algorithm 1 ([`region`]), the walls and the arm's
//! clearance to them ([`walls`]), the pushes of Algorithms 2 and 3
//! ([`push`]), the final straight reach ([`reach`]), and the [`Corridor`]
//! of one configuration, whose [`Corridor::verdict`] is the goal test
//! planners and executors share (docs/design.md, "Frames and geometry").

mod corridor;
pub mod frame;
pub mod pick;
pub mod push;
pub mod reach;
pub mod region;
pub mod walls;

pub use corridor::Corridor;
