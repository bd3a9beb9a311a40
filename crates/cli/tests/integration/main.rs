//! The command-line integration tests: one test binary (one link, one process for all of
//! them) whose modules each test one command or promise against the real `atta` binary;
//! `common` holds the helpers they share. Run one module with
//! `cargo test --release --test integration -- replay::`.

mod common;

mod array;
mod bench;
mod budget;
mod coevolution;
mod config;
mod controllers;
mod conventions;
mod docs;
mod evolve;
mod fidelity_page;
mod folders;
mod killpoints;
mod mpi;
mod multilevel;
mod optimisers;
mod replay;
mod reproduce;
mod signals;
// Real Slurm jobs of the documented MPI scripts (see the module's docs).
#[cfg(feature = "mpi")]
mod slurm;
mod sweep;
mod team_size;
mod teams;
mod transfer;
mod trust;
