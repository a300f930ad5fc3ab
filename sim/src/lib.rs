//! qftr-sim: a rapier2d hallway with people walking as leg pairs, a robot with lasers,
//! odometry drift and ground truth for every beam, and a real scanner's artefacts
//! ([`artefacts`], [`material`]: intermittent returns, invalid readings, mixed pixels, timing).
//! It knows nothing of QFTR.
//!
//! - [`SimConfig`] (module [`config`]): the resolved scenario; its defaults are `paper-hall`.
//! - [`Simulation`]: built from a configuration and a seed; [`Simulation::next_frame`] steps
//!   the physics to the next laser sample and returns a [`Frame`]: the scans taken at that
//!   instant, per-beam [`BeamLabel`]s, odometry and true pose, and every person's
//!   [`PersonTruth`].
//! - [`Scene`]: the static geometry (walls, clutter) for rendering and export.
//!
//! Inside, rapier2d holds the bodies (torsos, robot, walls, clutter; one collision-group layer
//! per laser for what each scan plane cuts); people's legs are not rapier colliders, which
//! would have to move before every laser frame: [`Caster::Rapier`] casts them as parry2d
//! shapes. A hall-specialised caster computes the scans in `f64` ([`Caster::Analytic`], about
//! 17x faster than [`Caster::Rapier`]) and is tested beam for beam against rapier's: over 99 % of hits agree within 0.1 mm, the rest
//! within rapier's `f32` error (thin legs hit at grazing angles several metres away). One seed drives everything, and the
//! simulator runs on one thread, so the same configuration and seed give identical frames on
//! every run and with any rayon pool.
//!
//! ```
//! use qftr_sim::{SimConfig, Simulation};
//! let mut cfg = SimConfig::default();
//! cfg.phase.truncate(1);
//! cfg.phase[0].duration_s = 0.5;
//! let mut sim = Simulation::new(&cfg, 7).unwrap();
//! let frame = sim.next_frame().unwrap();
//! assert_eq!(frame.scans.len(), 2);
//! assert_eq!(frame.scans[0].ranges.len(), 361);
//! ```
#![warn(missing_docs)]

pub mod artefacts;
pub mod behaviour;
mod building;
mod caster;
pub mod clutter;
pub mod config;
mod crowd;
mod error;
mod frame;
pub mod geom;
mod hall;
pub mod map;
mod map_field;
pub mod map_of_scene;
pub mod material;
mod mix;
mod odometry_errors;
mod plan;
mod raster_caster;
mod robot;
mod scene;
mod simulation;
mod spatial;
mod walk;
mod world;

pub use artefacts::{ArtefactModel, ArtefactsConfig};
pub use config::*;
pub use error::SimError;
pub use frame::{BeamLabel, Carried, CarriedKind, Frame, LegTruth, PersonTruth, Stop};
pub use geom::Shape2;
pub use scene::{Part, Scene, StaticKind, StaticObject};
pub use simulation::{BeamHit, Caster, Simulation};
