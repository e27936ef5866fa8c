//! One world's physics under model noise.

use super::PhysicsParams;

/// The physics of one world as factors on [`PhysicsParams`] and an offset
/// of the arm's push height: what model noise draws for a trial's world
/// ([`crate::uncertainty::Uncertainty::sample_physics`]). Every [`Job`]
/// carries one, so one batch may mix worlds and each backend builds each
/// job's world with its own.
///
/// [`Job`]: super::Job
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsDraw {
    /// Factor on `floor_friction`.
    pub floor_friction: f64,
    /// Factor on `contact_friction` (cylinder–cylinder and arm–cylinder).
    pub contact_friction: f64,
    /// Factor on `disc_mass`.
    pub disc_mass: f64,
    /// Offset of the arm's push height (m): the 3D evaluator's alone, as
    /// the 2D models have no height.
    pub push_height: f64,
}

impl PhysicsDraw {
    /// The nominal world: `PhysicsParams` as they are.
    pub const NOMINAL: PhysicsDraw = PhysicsDraw {
        floor_friction: 1.0,
        contact_friction: 1.0,
        disc_mass: 1.0,
        push_height: 0.0,
    };

    /// `params` in this world. The nominal draw gives `params` bit for bit
    /// (a product with 1.0 is exact), so nominal runs do not change.
    pub fn apply(&self, params: &PhysicsParams) -> PhysicsParams {
        PhysicsParams {
            floor_friction: params.floor_friction * self.floor_friction,
            contact_friction: params.contact_friction * self.contact_friction,
            disc_mass: params.disc_mass * self.disc_mass,
            ..*params
        }
    }

    /// The arm's push height in this world, for cylinders `height` tall
    /// whose nominal push height is `nominal`, kept on the cylinders.
    pub fn push_height(&self, nominal: f64, height: f64) -> f64 {
        (nominal + self.push_height).clamp(0.0, height)
    }
}

impl Default for PhysicsDraw {
    fn default() -> Self {
        PhysicsDraw::NOMINAL
    }
}
