//! How much the friction cap's convention moves the Fig. 9 thresholds at large F/W: the DEM
//! thresholds of the main job's levels (λ = 0.27, one pocket, three pockets) at F/W 4, 6, 10, 20
//! under the three sliding conventions (full dashpot — PFC, Table 1's reading; dashpot off
//! while sliding — LIGGGHTS/YADE; spring and dashpot capped together — LAMMPS) with each normal
//! force in the cap, against the default's, on the paper scenario; with the largest
//! |F_t|/(μ|F_n|) of the critical trial. Run from the repository's root:
//! `cargo run --release -p entrain-runner --example conventions [-- scenarios/paper.ron]`.

use entrain_contact::{CapNormal, ContactLaw, Sliding, TangentialSpec};
use entrain_runner::RunnerError;
use entrain_runner::context::Context;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::Level;
use entrain_runner::response::{Exact, Given, Response};
use entrain_runner::search::{Threshold, threshold};

const LEVELS: [Level; 3] = [
    Level::Lambda(0.27),
    Level::Pockets {
        k: 1,
        theory_lambda: 1.0,
    },
    Level::Pockets {
        k: 3,
        theory_lambda: 3.7,
    },
];
const FORCES: [f64; 4] = [4.0, 6.0, 10.0, 20.0];

/// Every threshold of the table on one law.
struct Table<'a> {
    ctx: &'a Context,
}

impl SceneUser for Table<'_> {
    type Output = Vec<Threshold>;

    fn with<L: ContactLaw>(self, mut scene: DemScene<L>) -> Result<Vec<Threshold>, RunnerError> {
        scene.friction = true;
        let ctx = self.ctx;
        let exact = Exact { pivot: &ctx.pivot };
        let mut out = vec![];
        for level in &LEVELS {
            for fw in FORCES {
                let given = Given::Force(ctx.units.force(fw));
                let guess = exact.solve(ctx.pulse, level, given).unwrap()?;
                out.push(threshold(&scene, ctx.pulse, level, given, guess, 1e-4)?);
            }
        }
        Ok(out)
    }
}

fn main() -> Result<(), RunnerError> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("scenarios/paper.ron".into());
    let loaded = entrain_runner::scenario::load(std::path::Path::new(&path))?;
    let ctx = &loaded.context;
    let conventions = [
        (Sliding::FullDashpot, CapNormal::Spring),
        (Sliding::FullDashpot, CapNormal::Total),
        (Sliding::NoDashpot, CapNormal::Spring),
        (Sliding::NoDashpot, CapNormal::Total),
        (Sliding::CapSum, CapNormal::Spring),
        (Sliding::CapSum, CapNormal::Total),
    ];
    let mut tables = vec![];
    for (sliding, cap_normal) in conventions {
        let mut law = ctx.law;
        let TangentialSpec::Linear {
            sliding: s,
            cap_normal: c,
            ..
        } = &mut law.tangential
        else {
            panic!("the scenario's law has no linear tangential axis");
        };
        (*s, *c) = (Some(sliding), cap_normal);
        tables.push(with_scene(ctx, &law, &ctx.control, Table { ctx })?);
    }
    println!(
        "| level | F/W | T/t_ff (default) | FullDashpot+Total | NoDashpot+Spring | NoDashpot+Total | CapSum+Spring | CapSum+Total | largest ratio (default; CapSum+Total) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut k = 0;
    for level in &LEVELS {
        for fw in FORCES {
            let base = tables[0][k];
            let moved: Vec<String> = tables[1..]
                .iter()
                .map(|t| format!("{:+.2e}", t[k].value / base.value - 1.0))
                .collect();
            let ratio = |t: &Threshold| t.friction.map_or(f64::NAN, |f| f.max_ratio);
            println!(
                "| {} | {fw} | {:.5} | {} | {:.2}; {:.3} |",
                level.label(),
                ctx.units.t_norm(base.value),
                moved.join(" | "),
                ratio(&base),
                ratio(&tables[5][k])
            );
            k += 1;
        }
    }
    Ok(())
}
