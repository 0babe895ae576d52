//! The board side: entry point, semihosting console, stack painting, exit status.

use core::fmt::Write;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use panic_semihosting as _;

/// The SRAM the program may use: SRAM1 + SRAM2 of the STM32F405 (`memory.x`).
const RAM_BYTES: usize = 128 * 1024;
/// The start of SRAM.
const RAM_START: usize = 0x2000_0000;
/// The word the free stack is painted with.
const PAINT: u32 = 0x5A5A_A5A5;
/// Bytes below the stack pointer left unpainted when painting (the painter's own frame).
const MARGIN: usize = 256;

unsafe extern "C" {
    /// End of the statics (`.data`, `.bss`, `.uninit`), from cortex-m-rt's `link.x`.
    static __sheap: u32;
    /// The initial stack pointer (the top of RAM), from `link.x`.
    static _stack_start: u32;
}

/// The lowest address of the stack region (the end of the statics), word aligned.
fn stack_floor() -> usize {
    (core::ptr::addr_of!(__sheap) as usize + 3) & !3
}

/// The top of the stack.
fn stack_top() -> usize {
    core::ptr::addr_of!(_stack_start) as usize
}

/// Paints the unused stack, from the end of the statics up to `MARGIN` bytes below the
/// current stack pointer, with [`PAINT`].
#[inline(never)]
fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = stack_floor();
    while p + MARGIN < sp {
        // SAFETY: `p` is word aligned, lies between the end of the statics and the live
        // part of the stack (more than MARGIN bytes below this frame's stack pointer), so
        // it is RAM that nothing else reads or writes.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// The deepest the stack has reached since [`paint_stack`], in bytes: from the top down
/// to the lowest word that no longer holds the paint.
fn stack_peak() -> usize {
    let mut p = stack_floor();
    let top = stack_top();
    // SAFETY: every address read is a word-aligned RAM address between the end of the
    // statics and the top of the stack.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

#[entry]
fn main() -> ! {
    static mut STORAGE: crate::run::Storage = crate::run::Storage::new();
    paint_stack();
    let Ok(mut out) = hio::hstdout() else {
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::bkpt();
        }
    };
    let status = match crate::run::run(STORAGE, &mut out) {
        Ok(()) => debug::EXIT_SUCCESS,
        Err(e) => {
            let _ = writeln!(out, "error: {e}");
            debug::EXIT_FAILURE
        }
    };
    let statics = stack_floor() - RAM_START;
    let _ = writeln!(
        out,
        "RAM: static {statics} B, stack peak {} B of {} KiB",
        stack_peak(),
        RAM_BYTES / 1024
    );
    debug::exit(status);
    loop {
        cortex_m::asm::bkpt();
    }
}

/// A fault (a stack overflow into the statics, a bad access) reports and exits with a
/// failure status instead of looping.
#[cortex_m_rt::exception]
unsafe fn HardFault(frame: &cortex_m_rt::ExceptionFrame) -> ! {
    if let Ok(mut out) = hio::hstdout() {
        let _ = writeln!(
            out,
            "error: hard fault at pc {:#010x} (lr {:#010x})",
            frame.pc(),
            frame.lr()
        );
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}
