//! The Run study: one simulation of one pulse with its recorders — the trajectory, the energy
//! account (Fig. 11), the contact events and, if asked, VTK particle files.

use std::time::Instant;

use entrain_contact::ContactLaw;
use entrain_dem::{Recorders, Stop};
use serde::{Deserialize, Serialize};

use super::{EnergyHistory, Output, StudySpec, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::{DemScene, SceneUser, with_scene};
use crate::level::Engine;
use crate::limits::Plan;
use crate::results::{Id, Kind, Measured, Observed, Row};
use crate::sink::{Sink, since};
use crate::units::{Pulse, impulse_norm};

/// The single-run study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Name (also the stem of its trajectory and energy files).
    pub name: String,
    /// Force F/W.
    pub f_over_w: f64,
    /// Duration T/t_ff.
    pub t_norm: f64,
    /// How long to simulate after the push ends, in t_ff (> 0); with `until_rest`, the most.
    pub duration_tff: f64,
    /// Go on after the push until the grain has come to rest (speed and spin below 1e-3 of
    /// √(g d) and √(g/d) for 0.2 t_ff), at most `duration_tff`: the energy histories of
    /// Fig. 11 then end settled. Default false.
    #[serde(default)]
    pub until_rest: bool,
    /// Trajectory and energy sampling interval, in t_ff (> 0). Default 0.01.
    #[serde(default = "default_sample")]
    pub sample_tff: f64,
    /// Also write VTK (.vtp) particle files at each sample.
    #[serde(default)]
    pub vtk: bool,
}

fn default_sample() -> f64 {
    0.01
}

impl StudySpec for RunSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        true
    }

    /// One computation, not units: the merge of a sharded run does it.
    fn in_shards(&self) -> bool {
        false
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let u = &ctx.units;
        let simulated = u.duration(self.t_norm) + u.duration(self.duration_tff);
        let steps = simulated / ctx.dt();
        let frames = (simulated / u.duration(self.sample_tff)).floor() + 1.0;
        Plan {
            units: 1.0,
            dem_runs: 1.0,
            dem_steps: steps + ctx.settle_steps(),
            longest_run: steps,
            files: 3.0 + if self.vtk { frames + 2.0 } else { 0.0 },
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            self.f_over_w.is_finite()
                && self.f_over_w >= 0.0
                && self.f_over_w <= crate::limits::MAX_F_OVER_W,
            ctx,
            "f_over_w",
            "must be finite and in [0, 1e6]",
        )?;
        require(positive(self.t_norm), ctx, "t_norm", "must be > 0")?;
        require(
            positive(self.duration_tff),
            ctx,
            "duration_tff",
            "must be > 0",
        )?;
        require(
            positive(self.sample_tff) && self.sample_tff <= self.duration_tff,
            ctx,
            "sample_tff",
            "must be > 0 and ≤ duration_tff",
        )
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let (row, history) = with_scene(
            ctx,
            &ctx.law,
            &ctx.control,
            WithDem {
                spec: self,
                ctx,
                sink,
            },
        )?;
        sink.append(&row)?;
        Ok(Output {
            rows: vec![row],
            energies: vec![history],
        })
    }
}

impl RunSpec {
    /// What this study's one trial is: its pulse, its stop conditions and its recorders, with
    /// `scene`'s longest run after the pulse set to `duration_tff`. `run` uses it, and so does
    /// the measurement of a run's cost per step (`examples/run_steps.rs`), so both run the same.
    pub fn configure<L: ContactLaw>(
        &self,
        scene: &mut DemScene<L>,
        ctx: &Context,
    ) -> (Pulse, Vec<Stop>, Recorders) {
        let u = &ctx.units;
        scene.max_time = u.duration(self.duration_tff);
        let pulse = Pulse {
            shape: ctx.pulse,
            force: u.force(self.f_over_w).max(0.0),
            duration: u.duration(self.t_norm),
        };
        let every = u.duration(self.sample_tff);
        let record = Recorders {
            trajectory: Some(every),
            bodies: vec![0],
            energies: Some(every),
            contacts: true,
        };
        let stops = if self.until_rest {
            vec![scene.at_rest()]
        } else {
            vec![]
        };
        (pulse, stops, record)
    }
}

struct WithDem<'a> {
    spec: &'a RunSpec,
    ctx: &'a Context,
    sink: &'a Sink,
}

impl SceneUser for WithDem<'_> {
    type Output = (Row, EnergyHistory);

    fn with<L: ContactLaw>(self, mut scene: DemScene<L>) -> Result<Self::Output, RunnerError> {
        let (spec, ctx) = (self.spec, self.ctx);
        let t0 = Instant::now();
        let u = &ctx.units;
        let (pulse, stops, record) = spec.configure(&mut scene, ctx);
        let (_, out) = scene.trial(&pulse, stops, record)?;
        let files =
            crate::records::write(self.sink.out(), &spec.name, &out, &scene, spec.vtk, ctx)?;
        self.sink.wrote(files);
        let row = Row {
            id: Id {
                study: spec.name.clone(),
                kind: Kind::Run,
                engine: Engine::Dem,
                target: None,
                case: None,
                key: format!("run:{}", spec.name),
            },
            m: Measured {
                outcome: Some(if out.crest_time.is_some() || out.pockets > 0 {
                    Observed::Moved
                } else {
                    Observed::Rocked
                }),
                f_over_w: Some(spec.f_over_w),
                t_s: Some(pulse.duration),
                t_norm: Some(spec.t_norm),
                i_norm: Some(impulse_norm(ctx.pulse, spec.f_over_w, spec.t_norm)),
                lambda_reached: Some(out.lambda_max),
                pockets: Some(out.pockets),
                converged: true,
                runs: 1,
                dt_s: Some(out.dt),
                wall_s: since(t0),
                note: format!("{:?}", out.reason),
                ..Measured::default()
            },
        };
        let moved = out.crest_time.is_some() || out.pockets > 0;
        let fate = if moved {
            format!(
                "{} pocket{}",
                out.pockets,
                if out.pockets == 1 { "" } else { "s" }
            )
        } else {
            "rocked".to_string()
        };
        let settled = if out.reason == entrain_dem::StopReason::AtRest {
            "at rest"
        } else {
            "not yet at rest"
        };
        let history = EnergyHistory {
            name: format!(
                "{}: F/W = {}, T/t_ff = {} (pulse 0–{:.3} ms); {fate}, {settled}",
                spec.name,
                spec.f_over_w,
                spec.t_norm,
                1e3 * pulse.duration
            ),
            pulse_end: pulse.duration,
            samples: out.records.energies,
            scale: u.energy,
        };
        Ok((row, history))
    }
}
