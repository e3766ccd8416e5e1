//! A counting global allocator proves the per-tick path of the stream
//! allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use waiter::plan::{plan, PlanRequest, PlanSettings};
use waiter::robot::Robot;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn zero_allocations_per_tick() {
    let robot = Robot::panda().unwrap();
    let plan = plan(
        &robot,
        &PlanRequest::paper_default().unwrap(),
        &PlanSettings::default(),
    )
    .unwrap();
    let mut command = [0.0f64; 7];
    let mut stream = plan.stream();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut ticks = 0usize;
    let mut sum = 0.0;
    while stream.next_into(&mut command) {
        sum += command[3];
        ticks += 1;
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "{} allocations over {ticks} ticks",
        after - before
    );
    assert_eq!(ticks, plan.ticks());
    assert!(sum.is_finite() && sum != 0.0);
    assert_eq!(
        command, [0.0; 7],
        "after the last command the arm is commanded at rest"
    );
}
