//! The module image the tests drive: the integration filter (KF) of the AUV example, synthesised with
//! small word dimensions.

use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::synth::{SynthOptions, synthesize};

/// The KF module's image.
pub fn kf_image() -> Vec<u64> {
    let g = dyndiag_examples::auv_software();
    let cover = dyndiag_graph::min_path_cover(&g);
    let opts = SynthOptions {
        dims: WordDims { state: 4, word: 2 },
        ..SynthOptions::default()
    };
    let model = synthesize(&g, &cover.paths, &opts).unwrap();
    let plan = dyndiag_live::plan::Plan::new(&model);
    let kf = model.modules.iter().position(|m| m == "KF").unwrap();
    plan.nodes[kf].image.clone()
}
