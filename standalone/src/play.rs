//! `rosin play`: Rosin live, on nice-plug's standalone host (JACK, ALSA through cpal, or
//! the `dummy` backend for headless use), with MIDI input. The same plugin type as the
//! CLAP/VST3 (`rosin_plugin::Rosin`): parameters at their defaults, MIDI as in the README.
//!
//! Every flag after `play` goes to nice-plug's standalone command line unchanged:
//! `--backend {auto,jack,alsa,dummy}`, `--sample-rate`, `--period-size`, `--midi-input`,
//! `--output-device`, `--connect-jack-midi-input`, ... (`rosin play --help` lists them).
//! Without an editor window it runs until SIGINT (Ctrl-C) or SIGTERM and then exits cleanly.

use anyhow::{Result, bail};
use clap::Args;

/// Arguments of `rosin play`: passed through to nice-plug's standalone host.
#[derive(Debug, Args)]
#[command(disable_help_flag = true)]
pub struct PlayArgs {
    /// nice-plug standalone options (`--backend dummy`, `--sample-rate 48000`, ...; `--help`
    /// lists them all).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub args: Vec<String>,
}

/// Run the standalone host until it is stopped.
pub fn run(args: &PlayArgs) -> Result<()> {
    let argv = std::iter::once(String::from("rosin play")).chain(args.args.iter().cloned());
    if !nice_plug::prelude::nice_export_standalone_with_args::<rosin_plugin::Rosin, _>(argv) {
        bail!("play: the audio backend failed (see the messages above)");
    }
    Ok(())
}
