//! Re-inflation: the embedded mesh moved back toward the input (Sacht, Jacobson,
//! Panozzo, Schüller, Sorkine-Hornung 2013, "Consistent volumetric discretizations
//! inside self-intersecting surfaces", SGP; gptoolbox `untangle.m`; the idea
//! underneath: Harmon, Panozzo, Sorkine, Zorin 2011, "Interference-aware geometric
//! modeling").

use serde::Serialize;

/// Where the re-inflation took its embedded target from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A local flow of the conflict regions, the rest of the mesh held at the input.
    Local,
    /// The flow's first embedded iterate (the local flow did not embed).
    Flow,
}

impl Target {
    /// The report's string.
    pub fn as_str(self) -> &'static str {
        match self {
            Target::Local => "local",
            Target::Flow => "flow",
        }
    }
}

/// What [`reinflate`] did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reinflation {
    /// Where the embedded target came from.
    pub target: Target,
    /// Vertices free to move (the conflict regions).
    pub region: usize,
    /// Local flow steps taken to reach the target.
    pub steps: u32,
    /// Rounds of moving back toward the input.
    pub rounds: u32,
    /// Exact tests run.
    pub tests: u32,
    /// Vertices at their input coordinates exactly (as the output format stores them).
    pub returned: usize,
    /// Vertices.
    pub vertices: usize,
    /// The largest distance of a vertex from its input position over the input's
    /// bounding-box diagonal (an upper bound of the symmetric Hausdorff distance).
    pub moved: f64,
}
