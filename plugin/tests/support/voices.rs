//! Voices built the way the plugin's worker builds them, for the switch tests.

use rosin_plugin::switch::BuildRequest;
use rosin_plugin::voice::Voice;

/// The voice `request` asks for (what the plugin's build worker makes).
pub fn build(request: &BuildRequest) -> Voice {
    Voice::new(&rosin_plugin::voice_config(
        &request.structure,
        request.rate_hz,
    ))
}
