//! Loop redesigns spread over audio blocks (issue 14): a string whose pitch or β moved far
//! from its design gets the same design as an all-at-once redesign, after a bounded number
//! of small steps, with the old design playing meanwhile; the engine's renders stay
//! deterministic.

use rosin::bow::FrictionConfig;
use rosin::controls::BowControls;
use rosin::engine::{DESIGN_STEP_SAMPLES, Engine};
use rosin::instrument::Instrument;
use rosin::player::PlayerConfig;
use rosin::string::design::{LoopSpec, design_loop};
use rosin::string::presets::CELLO_D3;
use rosin::string::waveguide::{FingerDamping, WaveguideOptions};

const OPTIONS: WaveguideOptions = WaveguideOptions {
    stiffness: true,
    finger_damping: FingerDamping::StoppedNotes,
    lossless: false,
    torsion: true,
};

/// A glide of a fifth, then the spread redesign: begun once, the old design in place
/// until the last step, then exactly the design of the new pitch and β.
#[test]
fn spread_redesign_equals_whole_redesign() {
    let fs = 192_000.0;
    let mut inst = Instrument::new(&[CELLO_D3], &[], fs, OPTIONS, &FrictionConfig::default());
    let w = &mut inst.strings_mut()[0];
    let open = *w.design();
    let pitch = CELLO_D3.open_freq_hz * 1.5;
    w.glide(pitch, 0.12);
    assert!(w.design_is_stale());
    assert!(w.start_redesign());
    assert!(!w.start_redesign(), "one redesign at a time");
    let mut steps = 0;
    while w.redesign_pending() {
        assert_eq!(
            w.design(),
            &open,
            "the old design plays until the new one is done"
        );
        assert!(w.advance_redesign());
        steps += 1;
    }
    assert!(!w.advance_redesign());
    assert!(!w.design_is_stale());
    assert_eq!(w.design_pitch_hz(), pitch);
    let want = design_loop(&LoopSpec {
        params: &CELLO_D3,
        length_m: CELLO_D3.stopped_length_m(pitch),
        sample_rate_hz: fs,
        stiffness: true,
        finger_stopped: true,
        lossless: false,
        beta: 0.12,
    });
    assert_eq!(w.design(), &want);
    assert!((50..1000).contains(&steps), "{steps} steps");
}

/// The engine at the plugin's defaults: a jump of a fifth on the bowed D string is
/// redesigned within the expected number of blocks (one step per DESIGN_STEP_SAMPLES),
/// and two engines fed the same blocks render the same samples.
#[test]
fn engine_redesigns_within_blocks_and_deterministically() {
    let config = PlayerConfig::new(48_000.0).engine;
    let mut a = Engine::new(&config);
    let mut b = Engine::new(&config);
    let mut controls = BowControls::default();
    controls.strings[2].bow_force_n = 0.8;
    controls.strings[2].bow_speed_mps = 0.1;
    controls.strings[2].beta = 0.1;
    let (mut ya, mut yb) = ([0.0f32; 64], [0.0f32; 64]);
    for _ in 0..20 {
        a.process(&controls, &mut ya);
        b.process(&controls, &mut yb);
    }
    let pitch = CELLO_D3.open_freq_hz * 1.5;
    controls.strings[2].pitch_hz = pitch;
    let mut blocks = 0;
    let mut done_after = None;
    while blocks < 2000 {
        a.process(&controls, &mut ya);
        b.process(&controls, &mut yb);
        assert_eq!(ya, yb, "block {blocks}");
        blocks += 1;
        let w = &a.instrument().strings()[2];
        // Designed near the new note (the redesign starts at the smoothed pitch of the
        // block that finds the design stale, within a few cents of the target).
        let cents = 1200.0 * (w.design_pitch_hz() / pitch).log2();
        if done_after.is_none() && !w.redesign_pending() && cents.abs() < 30.0 {
            done_after = Some(blocks);
        }
        if done_after.is_some_and(|d| blocks > d + 50) {
            break;
        }
    }
    let done = done_after.expect("the redesign completes");
    // The smoothed pitch reaches the new note within a few blocks; the design then takes
    // its steps at 64/DESIGN_STEP_SAMPLES per block.
    let steps_per_block = 64 / DESIGN_STEP_SAMPLES;
    assert!(done * steps_per_block > 50, "done after {done} blocks");
    assert!(done < 1000, "done after {done} blocks");
    assert!(ya.iter().all(|v| v.is_finite()));
}

/// After the player's reset (the host's reset or an all-sound-off, on the audio thread) the
/// strings stop at once but a stale loop is redesigned in steps, not whole inside the first
/// block; `Engine::reset` (offline) still designs the first block's loops whole.
#[test]
fn a_reset_on_the_audio_thread_spreads_the_redesign() {
    use rosin::performer::{Event, TimedEvent};
    use rosin::player::Player;
    let rate = 48_000.0;
    let mut player = Player::new(&PlayerConfig::new(rate));
    let (mut l, mut r) = ([0.0f32; 64], [0.0f32; 64]);
    // F3 held: its string's loop is redesigned for the stopped pitch.
    let note = [TimedEvent {
        sample: 0,
        event: Event::note_on(53, 0.6),
    }];
    player.process(&note, &mut l, &mut r);
    for _ in 0..(0.3 * rate) as usize / 64 {
        player.process(&[], &mut l, &mut r);
    }
    let stopped: Vec<usize> = (0..4)
        .filter(|&i| {
            let s = &player.engine().instrument().strings()[i];
            (s.design_pitch_hz() / s.params().open_freq_hz - 1.0).abs() > 0.01
        })
        .collect();
    assert_eq!(stopped.len(), 1, "F3 stops one string");
    let i = stopped[0];
    let design_before = player.engine().instrument().strings()[i].design_pitch_hz();
    player.reset();
    player.process(&[], &mut l, &mut r);
    let s = &player.engine().instrument().strings()[i];
    assert!(
        s.redesign_pending(),
        "the open string's loop is being redesigned in steps"
    );
    assert_eq!(
        s.design_pitch_hz(),
        design_before,
        "and the old design still plays"
    );
    for _ in 0..(0.1 * rate) as usize / 64 {
        player.process(&[], &mut l, &mut r);
    }
    let s = &player.engine().instrument().strings()[i];
    assert!(!s.redesign_pending());
    // (The open string is tuned by its pegs: the finger correction's open offset.)
    assert_eq!(
        s.design_pitch_hz(),
        s.pitch_hz(),
        "designed for the open string"
    );
    assert!((s.pitch_hz() / s.params().open_freq_hz - 1.0).abs() < 0.01);
    // The offline reset: the same move is designed whole in the first block.
    let config = PlayerConfig::new(rate).engine;
    let mut engine = Engine::new(&config);
    let mut controls = BowControls::default();
    controls.strings[i].pitch_hz = design_before;
    let mut y = [0.0f64; 64];
    engine.process_force(&controls, &mut y);
    engine.reset();
    controls.strings[i].pitch_hz = 0.0;
    engine.process_force(&controls, &mut y);
    let s = &engine.instrument().strings()[i];
    assert!(!s.redesign_pending());
    assert_eq!(s.design_pitch_hz(), s.params().open_freq_hz);
}
