//! Everything a race needs, built from the shipped parameter file and a
//! circuit: the bike, the track and its race line, the gain schedule, the
//! envelope with the full model's lateral limit, the lap plan and the rider.

use super::rider::{BikeFacts, Rider, RiderStyle, shipped_rider};
use super::{Finished, Settings, Snapshot, Stop};
use crate::lapsim::{self, Envelope, Lap};
use crate::schedule::Schedule;
use runtime::bike::{Bike, shipped_forces};
use runtime::forces::driveline::Driveline;
use runtime::track::{self, Track, TrackError};

/// The built-in default race's circuit: the main command races 21 laps of
/// it. Catalunya's 1 km main straight is where a Moto2 shows its top speed
/// (the check of issue 3 asks 270-305 km/h; at Sepang this bike and rider
/// reach 268 km/h); Sepang and the others stay available by name.
pub const DEFAULT_TRACK: &str = "Catalunya";

/// Grid speeds of the rider's schedule, m/s (10 to 295 km/h).
pub const SCHEDULE_SPEEDS: [f64; 8] = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 82.0];

/// Why a race cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The circuit or its race line could not be read.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// A parameter file is incomplete or has a wrong unit (the diagnostic
    /// names file, line and column).
    #[error(transparent)]
    Params(#[from] Box<model_spec::SpecError>),
    /// A shipped parameter file does not parse (a defect the tests catch).
    #[error(transparent)]
    Shipped(&'static model_spec::SpecError),
    /// The schedule could not be built.
    #[error("rider schedule: {0}")]
    Schedule(#[from] crate::schedule::ScheduleError),
}

/// Which race line the rider follows.
#[derive(Clone, Debug)]
pub enum RaceLine {
    /// The built-in circuit's (where it lies inside the track), else the
    /// computed one.
    Shipped,
    /// This line (a `racelines/` file, [`track::parse_line`]), which must
    /// lie inside the track.
    Given(track::Centreline),
    /// The minimum-curvature line of the circuit's centre line
    /// ([`track::min_curvature`]).
    Computed,
}

/// A race ready to run.
#[derive(Clone, Debug)]
pub struct Race {
    /// The bike.
    pub bike: Bike,
    /// The circuit's centre line with its widths (what "off track" means).
    pub track: Track,
    /// The rider (with the race line and the plan).
    pub rider: Rider,
    /// The envelope the plan was made with.
    pub envelope: Envelope,
}

impl Race {
    /// Rides `laps` laps (see [`super::run`]).
    pub fn run(
        &mut self,
        laps: u32,
        settings: &Settings,
        snap: &mut dyn FnMut(&Snapshot),
        progress: &mut dyn FnMut(f64),
    ) -> Result<Finished, Stop> {
        super::run(
            &self.bike,
            &self.track,
            &mut self.rider,
            laps,
            settings,
            snap,
            progress,
        )
    }

    /// The rider's regulators redesigned for the control period `period`
    /// (s): for a race run with other settings than the default ones
    /// (`Settings::step * Settings::control_every`), which the set-up
    /// designs them for.
    pub fn redesign_for(&mut self, period: f64) -> Result<(), crate::schedule::ScheduleError> {
        let style = &self.rider.style;
        self.rider.schedule = Schedule::build(
            &self.bike,
            &SCHEDULE_SPEEDS,
            style.schedule_points,
            style.schedule_reach,
            period,
        )?;
        Ok(())
    }

    /// The settings that race at step `step` (s) with the rider commanding
    /// at every step, its regulators redesigned for that period when it is
    /// not the default one.
    pub fn settings_for_step(
        &mut self,
        step: f64,
    ) -> Result<super::Settings, crate::schedule::ScheduleError> {
        let default = super::Settings::default();
        if step != default.step * default.control_every as f64 {
            self.redesign_for(step)?;
        }
        Ok(super::Settings {
            step,
            control_every: 1,
            ..default
        })
    }

    /// A race on a built-in circuit (`name`) or a centre-line CSV file, with
    /// the race line of the built-in circuit of that name when there is one
    /// and the centre line otherwise; `seed` drives the rider's variation.
    pub fn new(name: &str, seed: u64) -> Result<Race, SetupError> {
        Self::with_aero(name, seed, None)
    }

    /// [`Race::new`] with other aerodynamic coefficients than the shipped
    /// default (`None`): the rider's trims, regulators and lap plan are
    /// made with them, as a rider who knows the bike.
    pub fn with_aero(
        name: &str,
        seed: u64,
        aero: Option<runtime::forces::aero::AeroCoefficients>,
    ) -> Result<Race, SetupError> {
        let mut bike = Bike::default_racebike();
        if let Some(a) = aero {
            bike.aero = a;
        }
        Self::with_bike(name, seed, bike)
    }

    /// A race of `bike` (a race's true bike, [`crate::truth::drawn_bike`],
    /// or any other) on circuit `name`, as [`Race::new`]: the rider's
    /// trims, regulators and lap plan are made with this bike, as a rider
    /// who knows it.
    pub fn with_bike(name: &str, seed: u64, bike: Bike) -> Result<Race, SetupError> {
        Self::with_bike_on(name, RaceLine::Shipped, seed, bike)
    }

    /// [`Race::with_bike`] on the race line `line` chosen as [`RaceLine`]
    /// says. A given line that leaves the track is an error
    /// ([`Track::check_inside`]); a built-in one that does (Austin's) gives
    /// way to the computed line.
    pub fn with_bike_on(
        name: &str,
        line: RaceLine,
        seed: u64,
        bike: Bike,
    ) -> Result<Race, SetupError> {
        let centre = track::load(name)?;
        let track = Track::new(&centre)?;
        let computed = || -> Result<Track, TrackError> {
            Track::new(&track::min_curvature::race_line(
                &centre,
                track::min_curvature::MARGIN_M,
            )?)
        };
        let line = match line {
            // A line the user gave must lie inside the track.
            RaceLine::Given(l) => {
                let spline = Track::new(&l)?;
                track.check_inside(&l, &spline, track::LINE_TOLERANCE_M)?;
                spline
            }
            RaceLine::Computed => computed()?,
            RaceLine::Shipped => match track::race_line(name) {
                // A shipped line that leaves its track (TUMFTM's Austin, 1.16 m
                // beyond the edge at Turn 1) gives way to the computed one.
                Ok(l) => {
                    let spline = Track::new(&l)?;
                    match track.check_inside(&l, &spline, track::LINE_TOLERANCE_M) {
                        Ok(()) => spline,
                        Err(_) => computed()?,
                    }
                }
                // A circuit given as a centre line alone: its minimum-curvature
                // line (the centre line's kinks ask for steps in lean).
                Err(TrackError::Unknown { .. }) => computed()?,
                Err(e) => return Err(e.into()),
            },
        };
        // The regulators are designed for the control period the race loop
        // runs the rider at; the grid's reach and density are the rider's.
        let style = RiderStyle::from_file(shipped_rider().map_err(SetupError::Shipped)?)?;
        let settings = super::Settings::default();
        let schedule = Schedule::build(
            &bike,
            &SCHEDULE_SPEEDS,
            style.schedule_points,
            style.schedule_reach,
            settings.step * settings.control_every as f64,
        )?;
        Self::with(bike, track, line, schedule, seed)
    }

    /// A race of `bike` with a prepared schedule.
    pub fn with(
        bike: Bike,
        track: Track,
        line: Track,
        schedule: Schedule,
        seed: u64,
    ) -> Result<Race, SetupError> {
        let f = shipped_forces().map_err(SetupError::Shipped)?;
        let driveline = Driveline::from_file(f)?;
        let style = RiderStyle::from_file(shipped_rider().map_err(SetupError::Shipped)?)?;
        // The plan corners at its share of the full model's coasting-turn
        // limit (the rest is the margin for transients), capped, and no
        // harder than the steady turn holds at that speed (above ~45 m/s,
        // where the steady limit falls below the share: there the rider's
        // regulators interpolate between steady and coasting trims, and on
        // drawn bikes a plan that cornered beyond it ran off the track in
        // Spielberg's 245 km/h kink, 9 of 40 six-lap races against 4 with
        // it); the drive runs out at the steady-turn limit and the
        // resistances are the coasting turns' (Envelope::steady, ::coasting).
        let table: Vec<(f64, f64)> = schedule
            .speeds
            .iter()
            .zip(&schedule.limit)
            .zip(&schedule.steady_limit)
            .map(|((v, a), st)| (*v, (a * style.grip_share).min(style.lateral_cap).min(*st)))
            .collect();
        let steady: Vec<(f64, f64)> = schedule
            .speeds
            .iter()
            .copied()
            .zip(schedule.steady_limit.iter().copied())
            .collect();
        let coasting = schedule
            .speeds
            .iter()
            .copied()
            .zip(schedule.coasting_decel.iter().cloned())
            .collect();
        // The bike's own static geometry (MODEL.md's figures for the shipped
        // spec), computed from the generated functions: a spec edit moves the
        // plan with it.
        let geometry = bike.static_geometry();
        let (wheelbase, cog_height, front_share) = (
            geometry.wheelbase,
            geometry.cog_height,
            geometry.front_share,
        );
        let envelope = Envelope::new(
            &bike,
            &driveline,
            style.decel_max,
            wheelbase,
            cog_height,
            front_share,
        )
        .with_lateral_limit(table)
        .with_steady_limit(steady)
        .with_coasting(coasting)
        .with_brake_exponent(style.trail_brake_exponent)
        .with_lean_rate_limit(style.lean_rate_max);
        // The plan gives no more drive than the rider's front-load rule
        // lets it: a plan that drives harder out of corners than the rider
        // will is one the rider cannot follow (laps 4.4-5.0 % over it on
        // Silverstone and Austin, against 1.5-2.8 % with the rule).
        let envelope = envelope.with_front_keep(style.front_keep(bike.tyre_v.fy_max));
        let plan: Lap = lapsim::plan(&envelope, &line, 2.0);
        let facts = BikeFacts {
            mass_eff: envelope.mass_eff,
            front_static: front_share * envelope.mass * bike.model.params().g,
            wheelbase,
            cog_height,
            fx_max: bike.tyre_h.fx_max,
            fy_max: bike.tyre_h.fy_max,
            fy_max_front: bike.tyre_v.fy_max,
            g: bike.model.params().g,
        };
        let rider = Rider::new(schedule, line, plan, driveline, style, facts, seed);
        Ok(Race {
            bike,
            track,
            rider,
            envelope,
        })
    }
}
