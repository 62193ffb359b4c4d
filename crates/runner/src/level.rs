//! The vocabulary every study shares: which model answers ([`Engine`]), the response a study
//! asks for ([`Level`]), and what a model says happened to the grain ([`Answer`]).

use serde::{Deserialize, Serialize};

/// Which model answers a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Engine {
    /// The discrete-element engine.
    Dem,
    /// The exact rolling-pivot model.
    Pivot,
    /// The closed form (Eq. 5 of the paper).
    ClosedForm,
}

impl Engine {
    /// The name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Dem => "dem",
            Engine::Pivot => "pivot",
            Engine::ClosedForm => "closed_form",
        }
    }
}

/// A response to reach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Level {
    /// Mobility λ (> 0). The DEM reaches it when its potential rise is λ times the climb.
    Lambda(f64),
    /// Over the crest: λ = 1 for the analytic engines.
    Crest,
    /// k pockets downstream (DEM); the analytic engines use `theory_lambda` (the paper: 1 for
    /// one pocket, 3.7 for three).
    Pockets {
        /// Pockets (≥ 1).
        k: usize,
        /// λ of the analytic engines for this response (> 0).
        theory_lambda: f64,
    },
}

impl Level {
    /// The label in `results.csv`.
    pub fn label(&self) -> String {
        match self {
            Level::Lambda(l) => format!("lambda={l}"),
            Level::Crest => "crest".into(),
            Level::Pockets { k, .. } => format!("pockets={k}"),
        }
    }

    /// λ for the analytic engines.
    pub fn theory_lambda(&self) -> f64 {
        match self {
            Level::Lambda(l) => *l,
            Level::Crest => 1.0,
            Level::Pockets { theory_lambda, .. } => *theory_lambda,
        }
    }

    /// Whether two levels ask the DEM the same question (their theory λ aside).
    pub fn same_target(&self, other: &Level) -> bool {
        match (self, other) {
            (Level::Lambda(a), Level::Lambda(b)) => a == b,
            (Level::Crest, Level::Crest) => true,
            (Level::Pockets { k: a, .. }, Level::Pockets { k: b, .. }) => a == b,
            _ => false,
        }
    }
}

/// What a model says happened to the grain under one pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// Largest mobility λ reached (Eq. 6; > 1 past the crest, from the energy left).
    pub lambda: f64,
    /// Whether the grain crossed the crest of its pocket.
    pub crossed: bool,
    /// Pockets passed downstream, for a model that follows the grain beyond the crest (the
    /// DEM); `None` for the rolling models, which stop at the next pocket.
    pub pockets: Option<usize>,
}

impl Answer {
    /// Whether the response reached `level`. The DEM judges pockets by where the grain went
    /// and λ ≤ 1 by the crest as well as the height; the rolling models by their λ against
    /// the level's theory λ.
    pub fn reached(&self, level: &Level) -> bool {
        match (self.pockets, level) {
            (Some(_), Level::Lambda(l)) => self.lambda >= *l || self.crossed && *l <= 1.0,
            (Some(_), Level::Crest) => self.crossed,
            (Some(p), Level::Pockets { k, .. }) => p >= *k,
            (None, level) => self.lambda >= level.theory_lambda(),
        }
    }

    /// Whether the grain left its pocket: over the crest (or, for the rolling models, λ ≥ 1).
    pub fn moved(&self) -> bool {
        self.crossed || self.lambda >= 1.0 || self.pockets.is_some_and(|p| p >= 1)
    }
}
