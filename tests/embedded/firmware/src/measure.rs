//! Instruments of the benchmark: an instruction clock and a stack-depth probe.
//!
//! QEMU has no cycle-accurate model and its DWT cycle counter reads 0, but with
//! `-icount shift=0` its virtual clock advances exactly 1 ns per executed instruction, and the
//! SysTick timer counts that clock at the board's core frequency. [`Clock`] reads SysTick and
//! [`Calibration`] converts ticks to instructions by timing a loop of known length, so the
//! conversion factor is measured, not assumed.

use core::hint::black_box;
use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

/// SysTick's counter width: it counts down modulo 2²⁴.
const SYSTICK_MASK: u32 = 0x00FF_FFFF;

/// SysTick as a free-running down counter on the core clock (no interrupt).
pub struct Clock {
    _syst: SYST,
}

impl Clock {
    /// Takes SysTick and starts it free-running at the full 24-bit reload.
    pub fn start(mut syst: SYST) -> Self {
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(SYSTICK_MASK);
        syst.clear_current();
        syst.enable_counter();
        Self { _syst: syst }
    }

    /// The counter now.
    #[inline(always)]
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Ticks from `start` to `end` (both from [`Clock::now`]); correct for intervals under one
    /// wrap, 2²⁴ ticks (about 6.7·10⁸ instructions at 40 per tick).
    pub fn ticks(start: u32, end: u32) -> u32 {
        start.wrapping_sub(end) & SYSTICK_MASK
    }

    /// Runs `f` on `input` and returns its result with the ticks it took. The input passes
    /// through a black box after the first counter read and the result through one before the
    /// second: the optimiser may move pure arithmetic across a volatile read, but not across
    /// these, so everything that depends on `input` is counted.
    #[inline(always)]
    pub fn time<A, R>(&self, input: A, f: impl FnOnce(A) -> R) -> (R, u32) {
        let start = self.now();
        let out = black_box(f(black_box(input)));
        let end = self.now();
        (out, Self::ticks(start, end))
    }
}

/// Executes exactly 2·`n` instructions in its loop (`subs`, `bne`), for `n` ≥ 1.
#[inline(never)]
#[allow(unsafe_code)]
pub fn spin(n: u32) {
    // SAFETY: a register-only countdown; it touches no memory and leaves the stack alone.
    unsafe {
        core::arch::asm!(
            "0:",
            "subs {0}, {0}, #1",
            "bne 0b",
            inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

/// The measured conversion from SysTick ticks to instructions, and the cost of timing itself.
#[derive(Debug, Clone, Copy)]
pub struct Calibration {
    /// Instructions in the calibration interval (numerator of the conversion).
    pub instructions: u64,
    /// Ticks the calibration interval took (denominator).
    pub ticks: u64,
    /// Ticks an empty [`Clock::time`] takes.
    pub overhead_ticks: u32,
}

impl Calibration {
    /// Times `spin` at two lengths; their difference is exactly 2·(n2 − n1) instructions, free
    /// of the call overhead.
    pub fn measure(clock: &Clock) -> Self {
        const N1: u32 = 10_000;
        const N2: u32 = 1_010_000;
        let ((), t1) = clock.time(N1, spin);
        let ((), t2) = clock.time(N2, spin);
        let ((), overhead_ticks) = clock.time((), |()| ());
        Self {
            instructions: 2 * u64::from(N2 - N1),
            ticks: u64::from(t2.saturating_sub(t1)).max(1),
            overhead_ticks,
        }
    }

    /// Instructions of an interval that took `ticks` (the timing overhead removed), rounded to
    /// the nearest instruction. The resolution is one tick (instructions per tick).
    pub fn instructions(&self, ticks: u32) -> u64 {
        let net = u64::from(ticks.saturating_sub(self.overhead_ticks));
        (net * self.instructions + self.ticks / 2) / self.ticks
    }
}

/// Minimum, maximum and total of repeated measurements.
#[derive(Debug, Clone, Copy)]
pub struct Stats {
    /// Number of samples.
    pub count: u32,
    /// Smallest sample.
    pub min: u32,
    /// Largest sample.
    pub max: u32,
    /// Sum of the samples.
    pub total: u64,
}

impl Default for Stats {
    fn default() -> Self {
        Self { count: 0, min: u32::MAX, max: 0, total: 0 }
    }
}

impl Stats {
    /// Adds a sample.
    pub fn add(&mut self, sample: u32) {
        self.count += 1;
        self.min = self.min.min(sample);
        self.max = self.max.max(sample);
        self.total += u64::from(sample);
    }

    /// The mean, rounded to the nearest integer (0 without samples).
    pub fn mean(&self) -> u64 {
        let n = u64::from(self.count.max(1));
        (self.total + n / 2) / n
    }
}

/// The word the probe paints the unused stack with.
pub const PAINT: u32 = 0xCCCC_CCCC;

/// How far below the current stack pointer the probe paints: far more than the controller
/// needs, far less than the 4 MiB of RAM (painting it all would only cost time).
const WINDOW_BYTES: usize = 64 * 1024;

/// Words kept unpainted below the painter's own stack pointer, for its own prologue spills.
const GUARD_BYTES: usize = 64;

#[allow(unsafe_code)]
unsafe extern "C" {
    /// The lowest address the stack may grow to (cortex-m-rt's linker script: end of .bss).
    static _stack_end: u32;
}

/// A painted stretch of free stack, to find how deep code run after the painting reached.
pub struct StackProbe {
    low: usize,
    high: usize,
}

impl StackProbe {
    /// Paints the free stack below the caller with [`PAINT`]. Not inlined, so that it paints
    /// below its own frame, which is below the caller's.
    #[inline(never)]
    #[allow(unsafe_code)]
    pub fn paint() -> Self {
        let sp = cortex_m::register::msp::read() as usize;
        let high = (sp - GUARD_BYTES) & !3;
        let bottom = &raw const _stack_end as usize;
        let low = high.saturating_sub(WINDOW_BYTES).max(bottom);
        let mut addr = low;
        while addr < high {
            // SAFETY: [low, high) is below the live stack (the stack grows down and nothing
            // else runs: no interrupt is enabled) and above the end of .bss, so it is free RAM.
            unsafe { core::ptr::write_volatile(addr as *mut u32, PAINT) };
            addr += 4;
        }
        Self { low, high }
    }

    /// The lowest address written since [`StackProbe::paint`], or `None` if even the lowest
    /// painted word was overwritten (the code may have gone deeper than the window).
    #[allow(unsafe_code)]
    pub fn lowest_touched(&self) -> Option<usize> {
        let mut addr = self.low;
        while addr < self.high {
            // SAFETY: the words painted by `paint`, aligned and in RAM.
            if unsafe { core::ptr::read_volatile(addr as *const u32) } != PAINT {
                return (addr > self.low).then_some(addr);
            }
            addr += 4;
        }
        Some(self.high)
    }

    /// Bytes of stack used below `sp` (a stack pointer read before the measured code ran).
    pub fn depth_below(&self, sp: usize) -> Option<usize> {
        self.lowest_touched().map(|low| sp.saturating_sub(low))
    }
}

/// A [`Clock`] with its [`Calibration`]: times code in instructions.
pub struct Timer {
    clock: Clock,
    calibration: Calibration,
}

impl Timer {
    /// Takes SysTick, starts it and calibrates it.
    pub fn start(syst: SYST) -> Self {
        let clock = Clock::start(syst);
        let calibration = Calibration::measure(&clock);
        Self { clock, calibration }
    }

    /// The calibration it converts with.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Runs `f` on `input` as [`Clock::time`] and returns its result with the instructions it
    /// took ([`Calibration::instructions`]).
    #[inline(always)]
    pub fn count<A, R>(&self, input: A, f: impl FnOnce(A) -> R) -> (R, u32) {
        let (out, ticks) = self.clock.time(input, f);
        // At most 2²⁴ ticks of about 40 instructions: far below u32::MAX. The black box makes
        // the conversion (a u64 division) happen here: pure arithmetic may otherwise be sunk
        // past the next timing's first counter read and be counted there.
        (out, black_box(self.calibration.instructions(ticks) as u32))
    }
}
