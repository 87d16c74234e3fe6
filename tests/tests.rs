//! vestib's cross-crate and end-to-end tests, one binary: a module per area (each
//! opens with what it checks), and the helpers they share in [`util`].

mod util;

mod canal_scenes;
mod cli_batch;
mod cli_motion;
mod cli_sim;
mod cli_sweep;
mod clinical;
mod counts_vs_actilife;
mod counts_vs_agcounts;
mod epochs_pipeline;
mod figures;
mod fusion_vs_imufusion;
mod hostile_limits;
mod long_replay;
mod maneuvers;
mod modal_scenes;
mod motion_ground_truth;
mod nystagmus;
mod resource_limits;
mod serial_stream;
mod slurm_batch;
mod slurm_cluster;
mod sph_scenes;
mod study_pipeline;
mod units_plausibility;
