//! Support shared by the workspace's tests, examples and benchmarks (not
//! published, not part of any crate's API): one seeded random generator, a
//! counting global allocator, and the input of the Ruckig oracle.
//!
//! ```
//! let mut rng = waiter_testkit::Rng::new(7);
//! let x = rng.log_uniform(1e-3, 10.0);
//! assert!((1e-3..=10.0).contains(&x));
//! assert_eq!(waiter_testkit::Rng::new(7).unit(), waiter_testkit::Rng::new(7).unit());
//! ```
//!
//! # Limitations
//! - xorshift64 is fast and reproducible, not statistically strong: enough
//!   to spread test problems over their ranges, not for Monte Carlo
//!   estimates.

use std::alloc::{GlobalAlloc, Layout, System};

use rsruckig::prelude::{DataArrayOrVec, InputParameter};

/// The default seed (the 64-bit golden ratio).
pub const DEFAULT_SEED: u64 = 0x9e37_79b9_7f4a_7c15;

/// A fixed-seed xorshift64 generator: the same draws on every run and
/// machine.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (0 is replaced by [`DEFAULT_SEED`]: xorshift
    /// never leaves 0).
    pub fn new(seed: u64) -> Self {
        Self(if seed == 0 { DEFAULT_SEED } else { seed })
    }

    /// Uniform in `[0, 1)`, 53 random bits.
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + self.unit() * (hi - lo)
    }

    /// Log-uniform in `[lo, hi]` (both > 0): every decade equally likely.
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.unit() * (hi / lo).ln()).exp()
    }

    /// A rest-to-rest jerk-limited problem `[S, V, A1, A2, J]` over the
    /// ranges the planners are tested on: `S` in 1e-3..10 m, `V` in
    /// 0.05..5 m/s, `A1` in 0.1..20 m/s^2, `A2 = A1 / r` with `r` in 0.1..10,
    /// `J` in 1..1e3 m/s^3, each log-uniform.
    pub fn jerk_limited(&mut self) -> [f64; 5] {
        let a1 = self.log_uniform(0.1, 20.0);
        [
            self.log_uniform(1e-3, 10.0),
            self.log_uniform(0.05, 5.0),
            a1,
            a1 / self.log_uniform(0.1, 10.0),
            self.log_uniform(1.0, 1e3),
        ]
    }
}

std::thread_local! {
    /// This thread's allocations: the test harness's own threads (printing
    /// a finished test's result while the next one counts) do not land in
    /// a test's count.
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// A global allocator that counts allocations per thread; declare it in a
/// test binary with `#[global_allocator] static GLOBAL: Counting =
/// Counting;` and read [`allocations`] around the code that must not
/// allocate (on the thread that runs it).
pub struct Counting;

// SAFETY: every call is forwarded unchanged to the system allocator; the
// counter is a const-initialised thread-local without a destructor, which
// never allocates (`try_with` skips a thread being torn down).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations counted by [`Counting`] so far on this thread.
pub fn allocations() -> usize {
    ALLOCATIONS.with(std::cell::Cell::get)
}

/// Ruckig's input for the rest-to-rest problem `[S, V, A1, A2, J]` of one
/// degree of freedom (from 0 to `S`, accelerations `-A2..A1`).
pub fn ruckig_input([s, v, a1, a2, j]: [f64; 5]) -> InputParameter<1> {
    let mut input = InputParameter::new(None);
    ruckig_set(&mut input, [s, v, a1, a2, j]);
    input
}

/// Set `input` to the problem `[S, V, A1, A2, J]`, reusing its storage.
pub fn ruckig_set(input: &mut InputParameter<1>, [s, v, a1, a2, j]: [f64; 5]) {
    input.current_position[0] = 0.0;
    input.target_position[0] = s;
    input.max_velocity[0] = v;
    input.max_acceleration[0] = a1;
    input.min_acceleration = Some(DataArrayOrVec::Stack([-a2]));
    input.max_jerk[0] = j;
}
