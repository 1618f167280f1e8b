//! DESIGN.md `FlowStats`: what `meshfix flow` did to one mesh, serialize-only.
//!
//! Built from the library's [`crate::flow::FlowOutcome`]; every float goes through
//! [`finite`], so a report never holds NaN.

use serde::{Deserialize, Serialize};
use std::borrow::Cow;

use super::finite;
use crate::flow::{FlowOutcome, FlowParams, PhaseTimings, Repairs};

/// The flow of one file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowStats {
    /// `"cmcf"` or `"mcf"`.
    pub method: Cow<'static, str>,
    /// The stiffness that produced the output (`"auto"` resolved to the variant used).
    pub laplacian: Cow<'static, str>,
    /// The lumped mass.
    pub mass: Cow<'static, str>,
    /// The time step `h` of the attempt that produced the output, unit-area units.
    pub time_step: Option<f64>,
    /// Steps taken by the attempt that produced the output.
    pub iterations: u32,
    /// Flow time of the output (sum of its steps, unit-area units).
    pub flow_time: Option<f64>,
    /// What cleaning removed before the flow.
    pub repairs: Repairs,
    /// Why the flow stopped (see the README's list).
    pub stop_reason: Cow<'static, str>,
    /// Whether the flowed positions are free of self-intersections, tested on the
    /// coordinates as the output format stores them (STL: single precision); `null`
    /// when not tested (without `--until-embedded`).
    pub embedded: Option<bool>,
    /// Only when the flow ended intersecting as the output format stores it though
    /// its last iterate is free of self-intersections in double precision: `true`
    /// (the format's rounding is what intersects).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub embedded_in_double: Option<bool>,
    /// What was written for an assembly (`stop_reason` `between_components` only):
    /// `"kept"`, the parts as they are, or `"union"`, the boundary of their solid
    /// (`--assemblies union`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assembly: Option<Cow<'static, str>>,
    /// Why `--assemblies union` kept the parts (no solid mesh could be built).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assembly_note: Option<String>,
    /// Every attempt in order (`--laplacian auto` may restart from the input with
    /// another stiffness).
    pub attempts: Vec<Attempt>,
    /// The last step's convergence measure: M-weighted RMS displacement of the
    /// unit-area iterate per unit flow time.
    pub final_delta: Option<f64>,
    /// The output attempt's states, row 0 the input.
    pub history: Vec<HistoryEntry>,
    /// What `--reinflate` did; left out without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reinflation: Option<Reinflation>,
    /// Seconds per phase; left out under `--no-timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timings_s: Option<PhaseTimings>,
}

/// One run of the flow with one stiffness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// The stiffness.
    pub laplacian: Cow<'static, str>,
    /// Its time step (`auto`'s last attempt takes a longer one).
    pub time_step: Option<f64>,
    /// Steps taken.
    pub iterations: u32,
    /// Why it stopped.
    pub stop_reason: Cow<'static, str>,
}

/// The state after `iteration` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// Steps taken.
    pub iteration: u32,
    /// Flow time so far.
    pub flow_time: Option<f64>,
    /// Whether it self-intersects (`null`: not tested).
    pub intersecting: Option<bool>,
    /// Area, input frame.
    pub area: Option<f64>,
    /// Signed volume, input frame.
    pub signed_volume: Option<f64>,
    /// The largest distance of a vertex from its input position over the input's
    /// bounding-box diagonal: an upper bound of the symmetric Hausdorff distance
    /// between this state and the input (0 for the input).
    #[serde(default)]
    pub moved: Option<f64>,
}

/// What `--reinflate` did to the flow's first embedded iterate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reinflation {
    /// `"push"`: the embedded target pushes the faces in conflict past each
    /// other's planes; `"local"`: it is a local flow of the conflict regions (both
    /// with the rest held at the input; of the two, the result that moved least);
    /// `"flow"`: the flow's first embedded iterate.
    pub target: Cow<'static, str>,
    /// Vertices free to move (the conflict regions).
    pub region: usize,
    /// Local flow steps taken, over both of its local flows.
    pub steps: u32,
    /// Rounds of moving back toward the input.
    pub rounds: u32,
    /// Exact self-intersection tests run.
    pub tests: u32,
    /// Vertices at their input coordinates exactly, as the output format stores them.
    pub returned: usize,
    /// The mesh's vertices (cleaned).
    pub vertices: usize,
    /// Pairs between components that the output has (when the flow stopped at
    /// them, `between_components`, such pairs may stay).
    pub kept: usize,
    /// The largest distance of a vertex from its input position over the input's
    /// bounding-box diagonal (an upper bound of the symmetric Hausdorff distance).
    pub moved: Option<f64>,
}

impl FlowStats {
    /// The report of `outcome`, a flow run with `params`; `timings` unless
    /// `--no-timings`.
    pub fn new(params: &FlowParams, outcome: &FlowOutcome, timings: bool) -> FlowStats {
        FlowStats {
            method: Cow::Borrowed(params.method.as_str()),
            laplacian: Cow::Borrowed(outcome.laplacian.as_str()),
            mass: Cow::Borrowed(params.mass.as_str()),
            time_step: finite(outcome.time_step),
            iterations: outcome.iterations,
            flow_time: finite(outcome.flow_time),
            repairs: outcome.repairs,
            stop_reason: Cow::Borrowed(outcome.stop_reason.as_str()),
            embedded: outcome.embedded,
            embedded_in_double: outcome.embedded_in_double,
            assembly: (outcome.stop_reason == crate::flow::StopReason::BetweenComponents)
                .then_some(Cow::Borrowed("kept")),
            assembly_note: None,
            attempts: outcome
                .attempts
                .iter()
                .map(|a| Attempt {
                    laplacian: Cow::Borrowed(a.laplacian.as_str()),
                    time_step: finite(a.time_step),
                    iterations: a.iterations,
                    stop_reason: Cow::Borrowed(a.stop_reason.as_str()),
                })
                .collect(),
            final_delta: finite(outcome.final_delta),
            history: outcome
                .history
                .iter()
                .map(|h| HistoryEntry {
                    iteration: h.iteration,
                    flow_time: finite(h.flow_time),
                    intersecting: h.intersecting,
                    area: finite(h.area),
                    signed_volume: finite(h.signed_volume),
                    moved: finite(h.moved),
                })
                .collect(),
            reinflation: outcome.reinflation.as_ref().map(|r| Reinflation {
                target: Cow::Borrowed(r.target.as_str()),
                region: r.region,
                steps: r.steps,
                rounds: r.rounds,
                tests: r.tests,
                returned: r.returned,
                vertices: r.vertices,
                kept: r.kept,
                moved: finite(r.moved),
            }),
            timings_s: timings.then(|| outcome.timings.clone()),
        }
    }
}
