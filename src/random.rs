//! Seeded random grasp problems, for tests, benchmarks, reports and
//! `screwgrasp generate`.
//!
//! Contacts are placed on an object's surface (along random directions from
//! its centre) with the inward surface normal; the load is a random force
//! of about [`RandomSpec::load`] newtons plus a torque of about a third of
//! load times size. The generator is ChaCha8 seeded from a `u64`, so a seed
//! gives the same problem on every machine and rand release.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::contact::{Contact, ContactModel};
use crate::error::{InputError, InputErrorKind, check_positive};
use crate::grasp::Grasp;
use crate::math::{Real, Rotation3, UnitVector3, Vector3};
use crate::shape::Shape;
use crate::spatial::Wrench;

/// Which object the contacts are placed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShapeKind {
    /// A sphere of radius `size`.
    Sphere,
    /// A rotated ellipsoid with semi-axes between 0.5 and 1.5 `size`.
    Ellipsoid,
    /// A rotated box with half extents between 0.5 and 1.5 `size`.
    Box,
    /// A capped cylinder of radius `size`, half height 0.5 to 2 `size`.
    Cylinder,
}

impl ShapeKind {
    /// All shapes.
    pub const ALL: [ShapeKind; 4] = [
        ShapeKind::Sphere,
        ShapeKind::Ellipsoid,
        ShapeKind::Box,
        ShapeKind::Cylinder,
    ];

    /// Its name in the format's `object.shape` (`sphere`, `ellipsoid`,
    /// `box`, `cylinder`).
    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Ellipsoid => "ellipsoid",
            ShapeKind::Box => "box",
            ShapeKind::Cylinder => "cylinder",
        }
    }
}

/// Which contact models to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModelMix {
    /// Point contacts with Coulomb friction.
    Point,
    /// Soft fingers.
    Soft,
    /// Frictionless contacts.
    Frictionless,
    /// Each contact's model drawn at random (point, soft, frictionless in
    /// the ratio 3 : 2 : 1).
    Mixed,
}

/// What random problem to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomSpec {
    /// The number of contacts.
    pub contacts: usize,
    /// The object.
    pub shape: ShapeKind,
    /// The contact models.
    pub models: ModelMix,
    /// μ is drawn uniformly from this range.
    pub friction: (Real, Real),
    /// The object's size (m).
    pub size: Real,
    /// The load's size (N).
    pub load: Real,
    /// Whether to draw normal-force bounds (a lower bound on some contacts,
    /// a generous upper bound on others).
    pub bounds: bool,
}

impl Default for RandomSpec {
    /// Three point contacts on a 5 cm sphere, μ in [0.3, 1], a 10 N load.
    fn default() -> RandomSpec {
        RandomSpec {
            contacts: 3,
            shape: ShapeKind::Sphere,
            models: ModelMix::Point,
            friction: (0.3, 1.0),
            size: 0.05,
            load: 10.0,
            bounds: false,
        }
    }
}

/// A drawn problem.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomProblem {
    /// The contacts.
    pub grasp: Grasp,
    /// The external wrench (N, N·m about the origin).
    pub external: Wrench,
    /// The object the contacts lie on.
    pub shape: Shape,
}

fn uniform_unit(rng: &mut ChaCha8Rng) -> Vector3 {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.05 && n <= 1.0 {
            return v / n;
        }
    }
}

fn draw_shape(rng: &mut ChaCha8Rng, kind: ShapeKind, size: Real) -> Option<Shape> {
    let center = uniform_unit(rng) * rng.random_range(0.0..0.5 * size);
    let rotation = Rotation3::from_axis_angle(
        &UnitVector3::new_normalize(uniform_unit(rng)),
        rng.random_range(0.0..std::f64::consts::PI),
    );
    let mut dims = || {
        Vector3::new(
            rng.random_range(0.5..1.5),
            rng.random_range(0.5..1.5),
            rng.random_range(0.5..1.5),
        ) * size
    };
    match kind {
        ShapeKind::Sphere => Shape::sphere(center, size).ok(),
        ShapeKind::Ellipsoid => Shape::ellipsoid(center, dims(), rotation).ok(),
        ShapeKind::Box => Shape::cuboid(center, dims(), rotation).ok(),
        ShapeKind::Cylinder => {
            let h = rng.random_range(0.5..2.0) * size;
            Shape::cylinder(center, uniform_unit(rng), size, h).ok()
        }
    }
}

impl RandomSpec {
    /// Checks the spec: 1 to [`crate::MAX_CONTACTS`] contacts, a positive
    /// finite size, a finite non-negative load, `0 ≤ friction.0 ≤ friction.1`
    /// finite.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.contacts == 0 {
            return Err(InputError::new("contacts", InputErrorKind::Empty));
        }
        if self.contacts > crate::grasp::MAX_CONTACTS {
            return Err(InputError::new(
                "contacts",
                InputErrorKind::TooMany {
                    count: self.contacts,
                    limit: crate::grasp::MAX_CONTACTS,
                },
            ));
        }
        check_positive("size", self.size)?;
        if self.size > 1e50 {
            return Err(InputError::new(
                "size",
                InputErrorKind::Magnitude { value: self.size },
            ));
        }
        crate::error::check_nonnegative("load", self.load)?;
        let (lo, hi) = self.friction;
        crate::error::check_nonnegative("friction[0]", lo)?;
        crate::error::check_nonnegative("friction[1]", hi)?;
        if hi < lo {
            return Err(InputError::new(
                "friction[1]",
                InputErrorKind::BelowOther {
                    value: hi,
                    other: "friction[0]",
                    bound: lo,
                },
            ));
        }
        Ok(())
    }
}

/// Draws the problem `seed` of `spec` (validated first). A degenerate draw
/// is drawn again, up to 1000 times.
pub fn random_problem(spec: &RandomSpec, seed: u64) -> Result<RandomProblem, InputError> {
    spec.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..1000 {
        if let Some(p) = try_draw(spec, &mut rng) {
            return Ok(p);
        }
    }
    Err(InputError::new(
        "",
        InputErrorKind::NoDraw { attempts: 1000 },
    ))
}

fn try_draw(spec: &RandomSpec, rng: &mut ChaCha8Rng) -> Option<RandomProblem> {
    let shape = draw_shape(rng, spec.shape, spec.size)?;
    let center = shape.center();
    let mut contacts = Vec::with_capacity(spec.contacts);
    for _ in 0..spec.contacts.max(1) {
        let d = uniform_unit(rng);
        let hit = shape
            .line_hits(&center, &d)
            .into_iter()
            .find(|h| h.t > 0.0)?;
        let (lo, hi) = spec.friction;
        let mu = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        let model = match spec.models {
            ModelMix::Point => ContactModel::Point { friction: mu },
            ModelMix::Soft => ContactModel::Soft {
                friction: mu,
                torsional_friction: spec.size * rng.random_range(0.02..0.2),
            },
            ModelMix::Frictionless => ContactModel::Frictionless,
            ModelMix::Mixed => match rng.random_range(0..6) {
                0..=2 => ContactModel::Point { friction: mu },
                3 | 4 => ContactModel::Soft {
                    friction: mu,
                    torsional_friction: spec.size * rng.random_range(0.02..0.2),
                },
                _ => ContactModel::Frictionless,
            },
        };
        let mut c = Contact::new(hit.point, -hit.outward_normal.into_inner(), model).ok()?;
        if spec.bounds {
            if rng.random_bool(0.3) {
                c.min_normal_force = spec.load * rng.random_range(0.0..0.2);
            }
            if rng.random_bool(0.5) {
                c.max_normal_force =
                    Some(spec.load * rng.random_range(1.0..20.0) + c.min_normal_force);
            }
        }
        contacts.push(c);
    }
    let force = uniform_unit(rng) * spec.load * rng.random_range(0.5..1.5);
    let torque = uniform_unit(rng) * spec.load * spec.size * rng.random_range(0.0..0.3);
    Some(RandomProblem {
        grasp: Grasp::new(contacts).ok()?,
        external: Wrench::new(force, torque),
        shape,
    })
}

/// The same problem in other units: lengths (positions, torsional friction)
/// times `lf`, forces (bounds, the load) times `ff`, torques times both.
/// The optimal forces scale by `ff`; statuses do not change. `None` when
/// the rescaled values leave the accepted range.
pub fn rescale(grasp: &Grasp, w: &Wrench, lf: Real, ff: Real) -> Option<(Grasp, Wrench)> {
    let contacts = grasp
        .contacts()
        .iter()
        .map(|c| {
            let mut c = *c;
            c.position *= lf;
            if let ContactModel::Soft {
                friction,
                torsional_friction,
            } = c.model
            {
                c.model = ContactModel::Soft {
                    friction,
                    torsional_friction: torsional_friction * lf,
                };
            }
            c.min_normal_force *= ff;
            c.max_normal_force = c.max_normal_force.map(|m| m * ff);
            c
        })
        .collect();
    let scaled = Grasp::new(contacts).ok()?;
    Some((scaled, Wrench::new(w.force * ff, w.torque * ff * lf)))
}
