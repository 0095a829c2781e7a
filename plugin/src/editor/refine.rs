//! The playability map refined by simulation (issue 16 item 2, optional part): a coarse
//! grid of [`CELLS_PER_AXIS`] × [`CELLS_PER_AXIS`] cells of the Schelleng plane for the
//! note shown, each a steady bowing run of the core's Schelleng study
//! (`rosin::study::schelleng`, `SchellengStudy::run_cell`: primed Helmholtz motion,
//! then the friction law, the last periods classified, docs/physics.md §5.5, §6.2, §6.4),
//! the same code as `rosin schelleng`. The map draws each finished cell in its motion
//! class's colour under the analytic curves (`super::map`).
//!
//! Threads: the cells run on a worker thread the editor window owns ([`Refiner`]), never on
//! the audio thread and never on the GUI thread. The window sends a [`Job`] (note, bow
//! speed, string, body, friction model) when the note shown, its speed or the instrument
//! change ([`Job::close`]); a new job cancels the old one between two cells (the cell in
//! flight finishes and its result is dropped). Results come back through a channel the GUI
//! drains each frame. Dropping the [`Refiner`] (the window closing) cancels the job, ends
//! the thread and joins it: at most one cell's time (BENCHMARKS.md measures a cell).
//!
//! The study instrument is the plugin's string, body, friction model and stiffness, with
//! the study's own protocol: no torsion (as the analytic curves, `[S1]` §4.1), the study's
//! 96 kHz internal rate, the default priming, discarded and analysed periods.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;

use rosin::analysis::motion::MotionClass;
use rosin::body::Mode;
use rosin::bow::FrictionConfig;
use rosin::string::StringParams;
use rosin::study::schelleng::{
    DEFAULT_ANALYSE_PERIODS, DEFAULT_DISCARD_PERIODS, DEFAULT_PRIME_PERIODS, SchellengCell,
    SchellengConfig, SchellengStudy,
};
use rosin::study::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument};

use super::map::{BETA_RANGE, FORCE_RANGE_N};

/// Cells per axis of the simulated grid (β across, force up).
pub const CELLS_PER_AXIS: usize = 6;
/// Cells of the grid.
pub const NUM_CELLS: usize = CELLS_PER_AXIS * CELLS_PER_AXIS;
/// A job is redone when the note moves by more than this, cents (the cells are coarse: a
/// vibrato or a slide within it keeps them).
pub const NOTE_TOLERANCE_CENTS: f64 = 20.0;
/// A job is redone when the bow speed moves by more than this ratio.
pub const SPEED_TOLERANCE: f64 = 0.2;

/// Worker threads alive in this process (the open/close test checks they end).
static WORKERS: AtomicUsize = AtomicUsize::new(0);

/// Refinement worker threads alive in this process.
pub fn workers() -> usize {
    WORKERS.load(Ordering::Relaxed)
}

/// The grid's edges along one axis: `CELLS_PER_AXIS + 1` log-spaced values over `range`.
fn edges(range: (f64, f64)) -> [f64; CELLS_PER_AXIS + 1] {
    std::array::from_fn(|k| range.0 * (range.1 / range.0).powf(k as f64 / CELLS_PER_AXIS as f64))
}

/// The β edges of the cells (across the map's β range).
pub fn beta_edges() -> [f64; CELLS_PER_AXIS + 1] {
    edges(BETA_RANGE)
}

/// The force edges of the cells, N (across the map's force range).
pub fn force_edges_n() -> [f64; CELLS_PER_AXIS + 1] {
    edges(FORCE_RANGE_N)
}

/// The (β, force) cell `idx` is simulated at: its centre on the log axes. Cells are
/// numbered β-major: `idx = beta_idx * CELLS_PER_AXIS + force_idx`.
pub fn cell_centre(idx: usize) -> (f64, f64) {
    let (b, f) = (beta_edges(), force_edges_n());
    let (bi, fi) = (idx / CELLS_PER_AXIS, idx % CELLS_PER_AXIS);
    ((b[bi] * b[bi + 1]).sqrt(), (f[fi] * f[fi + 1]).sqrt())
}

/// What the cells are simulated for.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The bowed string.
    pub string: StringParams,
    /// The note it is stopped to, Hz.
    pub pitch_hz: f64,
    /// Bow speed, m/s (> 0).
    pub speed_mps: f64,
    /// The body's modes (empty: rigid).
    pub body_modes: Vec<Mode>,
    /// The friction model and contact.
    pub friction: FrictionConfig,
    /// Bending stiffness on.
    pub stiffness: bool,
    /// The string finger-stopped (η_F × 3) at every note.
    pub finger_stopped: bool,
}

impl Job {
    /// Close enough to `other` to keep its cells: the same instrument, the note within
    /// [`NOTE_TOLERANCE_CENTS`], the speed within [`SPEED_TOLERANCE`].
    pub fn close(&self, other: &Job) -> bool {
        self.string == other.string
            && self.body_modes == other.body_modes
            && self.friction == other.friction
            && self.stiffness == other.stiffness
            && self.finger_stopped == other.finger_stopped
            && (1200.0 * (self.pitch_hz / other.pitch_hz).log2()).abs() <= NOTE_TOLERANCE_CENTS
            && (self.speed_mps / other.speed_mps).ln().abs() <= SPEED_TOLERANCE.ln_1p()
    }

    /// The Schelleng study of this job: the study's protocol (module doc).
    pub fn config(&self) -> SchellengConfig {
        SchellengConfig {
            instrument: StudyInstrument {
                string: self.string,
                body_modes: self.body_modes.clone(),
                friction: self.friction,
                stiffness: self.stiffness,
                finger_stopped: self.finger_stopped,
                torsion: false,
                sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
            },
            bow_speed_mps: self.speed_mps,
            prime_periods: DEFAULT_PRIME_PERIODS,
            discard_periods: DEFAULT_DISCARD_PERIODS,
            analyse_periods: DEFAULT_ANALYSE_PERIODS,
        }
    }

    /// The grid's cells, in cell order ([`cell_centre`]).
    pub fn cells(&self) -> Vec<SchellengCell> {
        (0..NUM_CELLS)
            .map(|idx| {
                let (beta, force_n) = cell_centre(idx);
                SchellengCell {
                    f0_hz: self.pitch_hz,
                    beta,
                    force_n,
                }
            })
            .collect()
    }
}

/// One cell's result: its class, or `None` when the study cannot play it (β below what
/// the delay lines allow at this note).
pub type CellResult = Option<MotionClass>;

/// Per cell (cell order): `None` not yet simulated, `Some(result)` simulated.
pub type Cells = [Option<CellResult>; NUM_CELLS];

/// The GUI's end of the job channel: (generation, job).
type JobSender = mpsc::Sender<(u64, Job)>;

/// The worker's channels and the job it should be doing.
struct Worker {
    jobs: mpsc::Receiver<(u64, Job)>,
    results: mpsc::Sender<(u64, usize, CellResult)>,
    /// The job wanted now; the worker abandons a job between cells once it changes.
    current: Arc<AtomicU64>,
    /// Held while the thread runs ([`Refiner::alive`] watches it).
    _token: Arc<()>,
}

impl Worker {
    fn run(self) {
        // Counts this thread alive until it returns (also on a panic).
        struct Alive;
        impl Drop for Alive {
            fn drop(&mut self) {
                WORKERS.fetch_sub(1, Ordering::Relaxed);
            }
        }
        let _alive = Alive;
        while let Ok(mut job) = self.jobs.recv() {
            // Only the newest job queued matters.
            while let Ok(newer) = self.jobs.try_recv() {
                job = newer;
            }
            let (generation, job) = job;
            if self.current.load(Ordering::Relaxed) != generation {
                continue;
            }
            let Ok(study) = SchellengStudy::new(job.config()) else {
                continue;
            };
            for (idx, cell) in job.cells().iter().enumerate() {
                if self.current.load(Ordering::Relaxed) != generation {
                    break;
                }
                let result = study
                    .check(&[cell.f0_hz], &[cell.beta])
                    .ok()
                    .map(|()| study.run_cell(cell).class);
                if self.results.send((generation, idx, result)).is_err() {
                    return;
                }
            }
        }
    }
}

/// The editor window's refinement: a worker thread and the cells of the current job.
/// Dropping it stops and joins the thread.
pub struct Refiner {
    /// `None` until the first job (the thread starts then).
    thread: Option<(JobSender, JoinHandle<()>)>,
    results: Option<mpsc::Receiver<(u64, usize, CellResult)>>,
    current: Arc<AtomicU64>,
    generation: u64,
    job: Option<Job>,
    /// Per cell (cell order): `None` not yet simulated, `Some(None)` not playable.
    cells: Cells,
    /// The worker's token: upgradeable while its thread runs.
    alive: std::sync::Weak<()>,
}

impl Default for Refiner {
    fn default() -> Self {
        Self {
            thread: None,
            results: None,
            current: Arc::new(AtomicU64::new(0)),
            generation: 0,
            job: None,
            cells: [None; NUM_CELLS],
            alive: std::sync::Weak::new(),
        }
    }
}

impl Refiner {
    /// Simulate `job`'s cells, unless the current job is [`Job::close`] to it. Returns
    /// whether a new job started (the cells were cleared).
    ///
    /// - Allocates: the job and, the first time, the thread.
    pub fn request(&mut self, job: Job) -> bool {
        if self.job.as_ref().is_some_and(|j| j.close(&job)) {
            return false;
        }
        if self.thread.is_none() {
            let (job_tx, job_rx) = mpsc::channel();
            let (result_tx, result_rx) = mpsc::channel();
            let token = Arc::new(());
            self.alive = Arc::downgrade(&token);
            let worker = Worker {
                jobs: job_rx,
                results: result_tx,
                current: self.current.clone(),
                _token: token,
            };
            WORKERS.fetch_add(1, Ordering::Relaxed);
            let spawned = std::thread::Builder::new()
                .name("rosin-map-cells".into())
                .spawn(move || worker.run());
            match spawned {
                Ok(handle) => {
                    self.thread = Some((job_tx, handle));
                    self.results = Some(result_rx);
                }
                Err(_) => {
                    // No thread: the map shows the analytic curves only.
                    WORKERS.fetch_sub(1, Ordering::Relaxed);
                    return false;
                }
            }
        }
        self.generation += 1;
        self.current.store(self.generation, Ordering::Relaxed);
        self.cells = [None; NUM_CELLS];
        if let Some((tx, _)) = &self.thread {
            let _ = tx.send((self.generation, job.clone()));
        }
        self.job = Some(job);
        true
    }

    /// Take the results that arrived; whether any cell changed.
    pub fn poll(&mut self) -> bool {
        let Some(rx) = &self.results else {
            return false;
        };
        let mut changed = false;
        while let Ok((generation, idx, result)) = rx.try_recv() {
            if generation == self.generation && idx < NUM_CELLS {
                self.cells[idx] = Some(result);
                changed = true;
            }
        }
        changed
    }

    /// The cells of the current job (cell order): `None` not yet simulated, `Some(None)`
    /// not playable, `Some(Some(class))` simulated.
    pub fn cells(&self) -> &Cells {
        &self.cells
    }

    /// Cells of the current job simulated so far.
    pub fn done(&self) -> usize {
        self.cells.iter().filter(|c| c.is_some()).count()
    }

    /// The job the cells are for.
    pub fn job(&self) -> Option<&Job> {
        self.job.as_ref()
    }

    /// A handle that tells whether this refiner's worker thread still runs (it holds the
    /// token until it returns).
    pub fn alive(&self) -> std::sync::Weak<()> {
        self.alive.clone()
    }
}

impl Drop for Refiner {
    fn drop(&mut self) {
        // Cancel the job (the worker stops after the cell in flight), close the job
        // channel (its `recv` then fails and it returns) and wait for it.
        self.current.store(u64::MAX, Ordering::Relaxed);
        if let Some((tx, handle)) = self.thread.take() {
            drop(tx);
            let _ = handle.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// Cello D3 on the cello body, bowed at 0.1 m/s, the default friction curve.
    fn d3_job(pitch_hz: f64) -> Job {
        let set = rosin::string::string_set("cello").unwrap();
        Job {
            string: set.strings[2],
            pitch_hz,
            speed_mps: 0.1,
            body_modes: rosin::body::body_preset("cello").unwrap().modes.to_vec(),
            friction: FrictionConfig::default(),
            stiffness: true,
            finger_stopped: true,
        }
    }

    /// Poll until every cell of the current job is in (at most `timeout`).
    fn wait_all(refiner: &mut Refiner, timeout: Duration) {
        let start = Instant::now();
        while refiner.done() < NUM_CELLS {
            assert!(
                start.elapsed() < timeout,
                "{} of {NUM_CELLS} cells in {timeout:?}",
                refiner.done()
            );
            refiner.poll();
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The worker's classes for cello D3 are the study's own: each cell as
    /// `SchellengStudy::run_cell` classifies it, the study set up here the way
    /// `rosin schelleng --strings cello --string D --body cello --bow-speed 0.1
    /// --finger-stopped` does (no torsion, 96 kHz, the default periods). The grid spans
    /// the regimes: Helmholtz inside the analytic wedge, raucous above Eq. 4.
    #[test]
    fn the_worker_classes_are_the_studys() {
        let job = d3_job(146.83);
        let mut refiner = Refiner::default();
        assert!(refiner.request(job.clone()));
        let t0 = Instant::now();
        wait_all(&mut refiner, Duration::from_secs(300));
        let worker_s = t0.elapsed().as_secs_f64();
        let set = rosin::string::string_set("cello").unwrap();
        let study = SchellengStudy::new(SchellengConfig {
            instrument: StudyInstrument {
                string: set.strings[2],
                body_modes: rosin::body::body_preset("cello").unwrap().modes.to_vec(),
                friction: FrictionConfig::default(),
                stiffness: true,
                finger_stopped: true,
                torsion: false,
                sample_rate_hz: 96_000.0,
            },
            bow_speed_mps: 0.1,
            prime_periods: 10,
            discard_periods: 20,
            analyse_periods: 10,
        })
        .unwrap();
        let mut solver = rosin::playability::MinForceSolver::default();
        let mut classes = vec![];
        for (idx, cell) in job.cells().iter().enumerate() {
            let expected = study.run_cell(cell).class;
            assert_eq!(
                refiner.cells()[idx],
                Some(Some(expected)),
                "cell {idx}: {cell:?}"
            );
            let limits = study.limits(&mut solver, cell.f0_hz, cell.beta);
            classes.push((expected, cell.force_n, limits));
        }
        eprintln!(
            "D3 cells: {worker_s:.2} s for {NUM_CELLS} on the worker; {:?}",
            classes.iter().map(|c| c.0.name()).collect::<Vec<_>>()
        );
        let helmholtz_in_wedge = classes.iter().any(|(c, f, l)| {
            *c == MotionClass::Helmholtz && *f > l.min_force_eq11_n && *f < l.max_force_eq4_n
        });
        let raucous_above = classes
            .iter()
            .any(|(c, f, l)| *c == MotionClass::Raucous && *f > l.max_force_eq4_n);
        assert!(helmholtz_in_wedge && raucous_above, "{classes:?}");
    }

    /// A new job cancels the old one (its late results are dropped); a close one keeps
    /// the cells; dropping the refiner ends its thread.
    #[test]
    fn a_new_job_cancels_and_dropping_stops_the_thread() {
        let mut refiner = Refiner::default();
        assert!(refiner.request(d3_job(146.83)));
        assert!(
            !refiner.request(d3_job(146.83 * 2f64.powf(10.0 / 1200.0))),
            "10 cents"
        );
        let thread = refiner.thread.as_ref().unwrap().1.thread().id();
        let g = 196.0;
        assert!(refiner.request(d3_job(g)), "a new note");
        wait_all(&mut refiner, Duration::from_secs(300));
        assert_eq!(refiner.job().unwrap().pitch_hz, g);
        // The cells are the new note's (one of them checked against the study).
        let study = SchellengStudy::new(d3_job(g).config()).unwrap();
        let cell = d3_job(g).cells()[20];
        assert_eq!(refiner.cells()[20], Some(Some(study.run_cell(&cell).class)));
        assert_eq!(refiner.thread.as_ref().unwrap().1.thread().id(), thread);
        // Drop with a job queued: the worker is cancelled, ends and is joined.
        assert!(refiner.request(d3_job(220.0)));
        let alive = refiner.alive();
        assert!(alive.upgrade().is_some(), "the worker runs");
        let t0 = Instant::now();
        drop(refiner);
        eprintln!(
            "drop with a cell in flight: {:.1} ms",
            t0.elapsed().as_secs_f64() * 1e3
        );
        assert!(alive.upgrade().is_none(), "the worker has ended");
    }

    /// The cells tile the map's plane: edges at its β and force ranges, centres inside.
    #[test]
    fn cells_tile_the_plane() {
        let (b, f) = (beta_edges(), force_edges_n());
        assert!(
            (b[0] - BETA_RANGE.0).abs() < 1e-12 && (b[CELLS_PER_AXIS] - BETA_RANGE.1).abs() < 1e-12
        );
        assert!((f[0] - FORCE_RANGE_N.0).abs() < 1e-12);
        assert!((f[CELLS_PER_AXIS] - FORCE_RANGE_N.1).abs() < 1e-9);
        for idx in 0..NUM_CELLS {
            let (beta, force) = cell_centre(idx);
            let (bi, fi) = (idx / CELLS_PER_AXIS, idx % CELLS_PER_AXIS);
            assert!(beta > b[bi] && beta < b[bi + 1] && force > f[fi] && force < f[fi + 1]);
        }
    }
}
