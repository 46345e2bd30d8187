#!/usr/bin/env python3
"""cyclemodel.py - a cycle bracket for the measured calls of the self-test
image's count mode, from the executed instruction stream.

usage: cyclemodel.py SELFTEST.elf TRACE.log ICOUNT.log [--regs REGS.log]
       cyclemodel.py --filter SELFTEST.elf [SELFTEST.map]   (-dfilter of the register run)
       cyclemodel.py --code-filter SELFTEST.map             (-dfilter of the trace run)
       cyclemodel.py --calibrate

qemu has no cycle model and no DWT, so `make firmware-report` measures
instructions.  The tick budget is in cycles; this turns the stream of
executed instructions (qemu -singlestep -d exec,nochain: one "Trace" line per
instruction) into two estimates per measured call, using the Cortex-M4 TRM
r0p1 cycle counts ("Processor instruction timings", table 3-1, and the FPU's
table 7-1) for each instruction as objdump of the same ELF decodes it:

  lower   every instruction at its smallest documented count, zero-wait-state
          fetch (ART hits, or code in RAM): taken branch 1+P with P = 1;
          LDR/STR/VLDR/VSTR single 1 when pipelined behind another load/store
          single whose loaded register is not its base, else 2 (STR 1: the
          store's data phase overlaps the next instruction); SDIV/UDIV 2;
          IT 0 when folded onto a preceding 16-bit instruction; an
          instruction inside an IT block 1 (its condition may fail: the
          trace does not say); VDIV/VSQRT 14, of which the 13 after issue
          overlap the integer instructions that follow (the FPU runs them
          out of order), so only the next FP instruction waits for them.
  upper   every instruction at its largest documented count: P = 3; loads 2,
          +1 when the base register was written by the instruction before
          (no forwarding to address generation), +1 for a PC-relative load
          (contention with the fetch unit); stores 2; SDIV/UDIV 12; IT 1;
          VDIV/VSQRT 14 with no overlap; plus flash with 5 wait states and
          no cache, nothing overlapped: each 128-bit flash line the fetch
          stream moves to costs 6 cycles (1 + 5 wait states; staying within
          a line is free: the line buffer holds it), each taken branch 6 more
          (a sequential prefetch already started must finish first), and
          each word a load reads from flash 5 wait states (then the next
          fetch re-reads its line).  Serial fetch and execute is what makes
          it an upper figure: on the part, prefetch overlaps sequential fetch.
  art     (information, not a bound of the part) the upper model with the
          ART accelerator on: instruction cache 64 x 128-bit lines, data
          cache 8 x 128-bit lines (RM0090), simulated fully associative LRU
          (RM0090 gives the size, not the organisation), both empty at the
          start of every measured call, a miss costing what the upper model
          charges and a hit nothing.  For LRU an empty cache is the worst
          start, so it bounds a warm start under that assumption.

Not modelled: the scripted ticks run the self-test's fake HAL (RAM); on
the board the bxCAN register accesses (APB1, 42 MHz) and interrupts add
cycles to a tick that neither figure contains.

A data read's address is known when it is PC-relative (a literal) or, with
--regs, from the register dump of a second qemu run (-d exec,cpu with
-dfilter on the register-based load instructions); without it every
register-based load whose base is not SP is charged as a flash read in the
upper and art figures.

Segments: the self-test's measure()/measure_ctx() call fn through one blx
between two SysTick reads; a segment is every instruction from fn's first to
its return (the instructions the section-5 count comprises, plus the
empty wrapper's bx lr, which the count subtracts).  The segment's entry names
it: run_X -> the HOT function run_X calls, tick_body -> fw_core_tick (tick
number in order), run_empty/ctx_empty -> the empty wrapper, run_nops -> 200
nops.  Ticks take their class, their frames in and out and their
evaluations and linearisations from the "icount fw_core_tick tick-N COUNT
CLASS rx=N tx=N ev=N lin=N" lines of the count log.

Prints the model, the calibration, "cycles-call" and "cycles-tick" lines,
one "cycles-verdict CLASS LOWER UPPER" line per tick class (worst of each)
for report.sh, "cycles-share" lines (the sustained load: see
sustained_share) and one "cycles-each" line per tick that is not quiet;
exit status 1 when a traced instruction is not in the
disassembly or has no cycle class, a segment's instruction count disagrees
with the count log by more than one (SysTick's own jitter at an icount
slice end), or a calibration stream is off the TRM's figure; 0 otherwise.
"""
import re
import subprocess
import sys
from collections import OrderedDict

CONDS = {"eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al"}

# Base mnemonics by cycle class (Cortex-M4 TRM r0p1 table 3-1, FPU table 7-1).
ALU1 = set("""mov mvn add adc sub sbc rsb and orr eor bic orn tst teq cmp cmn lsl lsr asr ror rrx neg
mul mla mls smull umull smlal umlal smulbb smulbt smultb smultt smlabb smlabt smlatb smlatt smulwb smulwt
smlawb smlawt smlad smladx smlsd smlsdx smlald smlaldx smlsld smlsldx smmul smmulr smmla smmlar smmls smmlsr
smuad smuadx smusd smusdx umaal clz rbit rev rev16 revsh sxtb sxth uxtb uxth sxtab sxtah uxtab uxtah
sxtb16 uxtb16 sxtab16 uxtab16 bfi bfc ubfx sbfx movw movt adr addw subw ssat usat ssat16 usat16
sadd8 sadd16 ssub8 ssub16 sasx ssax uadd8 uadd16 usub8 usub16 uasx usax qadd qsub qdadd qdsub qadd8 qadd16
qsub8 qsub16 qasx qsax uqadd8 uqadd16 uqsub8 uqsub16 uqasx uqsax shadd8 shadd16 shsub8 shsub16 uhadd8
uhadd16 uhsub8 uhsub16 usad8 usada8 sel pkhbt pkhtb nop cpsid cpsie mrs msr sev yield""".split())
S_OK = set("mov mvn add adc sub sbc rsb and orr eor bic orn lsl lsr asr ror rrx neg mul mla smull umull smlal umlal".split())
DIV = {"sdiv", "udiv"}
LD1 = {"ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "ldrex", "ldrexb", "ldrexh", "ldrt", "ldrbt", "ldrht"}
ST1 = {"str", "strb", "strh", "strex", "strexb", "strexh", "strt", "strbt", "strht"}
LDD = {"ldrd", "strd"}
LDM = {"ldm", "ldmia", "ldmfd", "ldmdb", "ldmea", "pop", "stm", "stmia", "stmea", "stmdb", "stmfd", "push"}
BR = {"b", "bl", "blx", "bx", "cbz", "cbnz", "tbb", "tbh"}
BARRIER = {"dmb", "dsb", "isb"}
V1 = {"vadd", "vsub", "vmul", "vneg", "vabs", "vcmp", "vcmpe", "vcvt", "vcvtr", "vnmul", "vmrs", "vmsr"}
V3 = {"vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"}
VDIV = {"vdiv", "vsqrt"}
VLS = {"vldr", "vstr"}
VLM = {"vldm", "vldmia", "vldmdb", "vstm", "vstmia", "vstmdb", "vpush", "vpop"}
BASES = ALU1 | DIV | LD1 | ST1 | LDD | LDM | BR | BARRIER | V1 | V3 | VDIV | VLS | VLM | {"vmov", "it"}

FLASH_LO, FLASH_HI = 0x08000000, 0x08100000
LINE = 16       # bytes in a flash line (128 bits)
FLASH_LINE = 6  # cycles to read a line: 1 + 5 wait states at 168 MHz
FLASH_WS = 5    # wait states a data read from flash adds


def split_mnemonic(m):
    """'vmovne.f32' -> ('vmov', True); 'movseq' -> ('mov', True); 'bls' -> ('b', True)."""
    m = m.lower()
    for q in (".n", ".w"):
        if m.endswith(q):
            m = m[:-2]
    if m.startswith("v"):
        m = m.split(".", 1)[0]
    elif "." in m:
        m = m.split(".", 1)[0]
    if m.startswith("it") and set(m[2:]) <= {"t", "e"}:
        return "it", False
    for n in range(len(m), 0, -1):
        base, rest = m[:n], m[n:]
        if base not in BASES:
            continue
        if rest == "":
            return base, False
        if rest in CONDS:
            return base, True
        if base in S_OK and rest[:1] == "s" and (rest[1:] == "" or rest[1:] in CONDS):
            return base, rest[1:] != ""
    return None, False


REG = re.compile(r"\b(r\d+|sp|lr|pc|ip|fp|sl|sb)\b")
ALIAS = {"ip": "r12", "fp": "r11", "sl": "r10", "sb": "r9", "sp": "r13", "lr": "r14", "pc": "r15"}


def regname(r):
    return ALIAS.get(r, r)


def reglist_count(ops):
    """Registers in a {..} list, ranges expanded; d registers count 2 (single-precision words)."""
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 0, False
    n, pc = 0, False
    for part in m.group(1).split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            a, b = part.split("-")
            k = int(b.strip()[1:]) - int(a.strip()[1:]) + 1
            n += 2 * k if a.strip().startswith("d") else k
        else:
            n += 2 if part.startswith("d") else 1
            pc |= part in ("pc", "r15")
    return n, pc


class Insn:
    __slots__ = ("addr", "size", "mnem", "ops", "func", "base", "cond", "kind", "dst", "mbase",
                 "pcrel", "lit", "nlist", "haspc", "it_n", "fp", "wregs")


def disassemble(elf):
    out = subprocess.run(["arm-none-eabi-objdump", "-d", elf], check=True, capture_output=True, text=True).stdout
    insns, funcs = {}, {}
    func = None
    fre = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
    for line in out.splitlines():
        fm = fre.match(line)
        if fm:
            func = fm.group(2)
            funcs[func] = int(fm.group(1), 16)
            continue
        parts = line.split("\t")
        if len(parts) < 3 or not parts[0].strip().endswith(":"):
            continue
        try:
            addr = int(parts[0].strip()[:-1], 16)
        except ValueError:
            continue
        raw = parts[1].split()
        if not raw or any(len(h) != 4 for h in raw):
            continue  # .word / .short data
        mnem = parts[2].strip()
        if mnem.startswith("."):
            continue
        i = Insn()
        i.addr, i.size, i.mnem = addr, 2 * len(raw), mnem
        i.ops = parts[3].strip() if len(parts) > 3 else ""
        i.func = func
        decode(i)
        insns[addr] = i
    return insns, funcs


def decode(i):
    base, cond = split_mnemonic(i.mnem)
    i.base, i.cond = base, cond
    ops = i.ops.split("@")[0].strip()
    i.pcrel, i.lit, i.mbase, i.dst = False, None, None, None
    i.nlist, i.haspc, i.it_n = 0, False, 0
    i.fp = bool(base) and base.startswith("v")
    regs = [regname(r) for r in REG.findall(ops)]
    i.wregs = set()
    if base is None:
        i.kind = None
        return
    if base == "it":
        i.kind = "it"
        i.it_n = len(i.mnem) - 1  # it=1, itt=2, ittt=3, itttt=4
        return
    if base in LD1 | ST1 | LDD | VLS:
        i.kind = "ld" if base in LD1 else "st" if base in ST1 else "ldd" if base in LDD else "vls"
        m = re.search(r"\[([a-z0-9]+)", ops)
        if m:
            i.mbase = regname(m.group(1))
        if i.mbase == "r15":
            i.pcrel = True
            # the literal's address: Align(PC, 4) + 4 +- imm (objdump also prints it)
            lm = re.search(r"\[pc,\s*#(-?\d+)\]", ops)
            i.lit = ((i.addr + 4) & ~3) + (int(lm.group(1)) if lm else 0)
        if base in LD1:
            i.dst = regs[0] if regs else None
            i.wregs = {i.dst}
            if "]!" in ops or re.search(r"\],", ops):
                i.wregs.add(i.mbase)
        elif base == "ldrd":
            i.wregs = set(regs[:2])
        elif base in ST1 | {"strd"}:
            if "]!" in ops or re.search(r"\],", ops):
                i.wregs = {i.mbase}
        i.haspc = i.dst == "r15"
        if base == "vldr" or base == "vstr":
            i.nlist = 2 if re.match(r"\s*d\d", ops) else 1
        return
    if base in LDM:
        i.kind = "ldm"
        i.nlist, i.haspc = reglist_count(ops)
        i.mbase = "r13" if base in ("push", "pop") else (regs[0] if regs else None)
        if base in ("pop", "ldm", "ldmia", "ldmfd", "ldmdb", "ldmea"):
            m = re.search(r"\{([^}]*)\}", ops)
            i.wregs = {regname(r) for r in REG.findall(m.group(1))} if m else set()
        if "!" in ops or base in ("push", "pop"):
            i.wregs.add("r13" if base in ("push", "pop") else regname(regs[0]))
        return
    if base in VLM:
        i.kind = "vlm"
        i.nlist, _ = reglist_count(ops)
        i.mbase = "r13" if base in ("vpush", "vpop") else (regs[0] if regs else None)
        if "!" in ops or base in ("vpush", "vpop"):
            i.wregs = {"r13"} if base in ("vpush", "vpop") else {regname(regs[0])}
        return
    if base in BR:
        i.kind = "br"
        if base in ("bl", "blx"):
            i.wregs = {"r14"}
        return
    if base in DIV:
        i.kind = "div"
    elif base in BARRIER:
        i.kind = "barrier"
    elif base in V1:
        i.kind = "v1"
    elif base in V3:
        i.kind = "v3"
    elif base in VDIV:
        i.kind = "vdiv"
    elif base == "vmov":
        # two core registers <-> two singles or a double: 2; otherwise 1
        i.kind = "vmov2" if len(regs) >= 2 else "v1"
        if regs and not ops.startswith("s") and not ops.startswith("d"):
            i.wregs = set(regs[:2] if len(regs) >= 2 else regs[:1])
    else:
        i.kind = "alu"
        if regs and base not in ("cmp", "cmn", "tst", "teq", "cpsid", "cpsie", "nop", "msr"):
            # the long multiplies write RdLo and RdHi
            i.wregs = set(regs[:2]) if base in ("smull", "umull", "smlal", "umlal", "umaal") else {regs[0]}
    if base in ("vmrs",) and regs:
        i.wregs = {regs[0]}
    i.haspc = "r15" in i.wregs and i.kind == "alu"


class Model:
    """Cycle estimates of one instruction stream (a segment)."""

    def __init__(self):
        self.lo = self.hi = self.art = 0
        self.n = 0
        self.prev = None      # previous Insn
        self.it_left = 0      # instructions left in the current IT block
        self.fpu_free = 0     # lower: cycle at which the FPU is free after a VDIV
        self.line = None      # upper: flash line the fetch buffer holds
        self.icache = OrderedDict()
        self.dcache = OrderedDict()
        self.aline = None     # art: line the fetch buffer holds
        self.flash_reads = 0
        self.unknown_reads = 0
        self.vdivs = 0

    @staticmethod
    def _lru(cache, line, ways):
        if line in cache:
            cache.move_to_end(line)
            return True
        cache[line] = True
        if len(cache) > ways:
            cache.popitem(last=False)
        return False

    def step(self, i, taken, daddr=None):
        """i: Insn; taken: the next executed PC is not i.addr + i.size; daddr: the
        data address of a load when known (else None)."""
        k = i.kind
        prev = self.prev
        in_it = self.it_left > 0
        if k == "it":
            self.it_left = i.it_n
        elif in_it:
            self.it_left -= 1
        pipelined = (prev is not None and prev.kind in ("ld", "st", "vls")
                     and not (prev.kind == "ld" and i.mbase is not None and i.mbase in prev.wregs))
        dep_base = prev is not None and i.mbase is not None and i.mbase in prev.wregs
        P = taken or i.haspc
        if k == "alu":
            lo, hi = 1, 1
        elif k == "div":
            lo, hi = 2, 12
        elif k in ("ld", "vls") and i.base in ("ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "ldrex", "ldrexb",
                                               "ldrexh", "ldrt", "ldrbt", "ldrht", "vldr"):
            extra = 1 if i.nlist == 2 else 0  # VLDR.64: 3
            lo = (1 if pipelined else 2) + extra
            hi = 2 + extra + (1 if dep_base else 0) + (1 if i.pcrel else 0)
        elif k in ("st", "vls"):
            extra = 1 if i.nlist == 2 else 0
            lo, hi = 1 + extra, 2 + extra + (1 if dep_base else 0)
        elif k == "ldd":
            lo, hi = 3, 3 + (1 if dep_base else 0) + (1 if i.pcrel else 0)
        elif k in ("ldm", "vlm"):
            lo, hi = 1 + i.nlist, 1 + i.nlist + (1 if dep_base and i.mbase != "r13" else 0)
        elif k == "br":
            lo = hi = 2 if i.base in ("tbb", "tbh") else 1
        elif k == "barrier":
            lo, hi = 1, 4
        elif k == "it":
            lo = 0 if (prev is not None and prev.size == 2) else 1
            hi = 1
        elif k == "v1":
            lo = hi = 1
        elif k == "vmov2":
            lo = hi = 2
        elif k == "v3":
            lo = hi = 3
        elif k == "vdiv":
            lo = hi = 14
            self.vdivs += 1
        else:
            raise ValueError("no cycle class for %08x %s %s" % (i.addr, i.mnem, i.ops))
        if P:
            lo += 1
            hi += 3
        if in_it and k != "br" and not P:
            lo = min(lo, 1)
        # lower: VDIV/VSQRT overlap the integer instructions after them
        if k == "vdiv":
            issue = max(self.lo, self.fpu_free)
            self.lo = issue + 1
            self.fpu_free = issue + 14
            lo = 0
        elif i.fp and self.fpu_free > self.lo:
            self.lo = self.fpu_free
        self.lo += lo
        self.hi += hi
        self.art += hi
        # upper and art: instruction fetch from flash
        if FLASH_LO <= i.addr < FLASH_HI:
            for line in sorted({i.addr // LINE, (i.addr + i.size - 1) // LINE}):
                if line != self.line:
                    self.hi += FLASH_LINE
                    self.line = line
                if line != self.aline:
                    if not self._lru(self.icache, line, 64):
                        self.art += FLASH_LINE
                    self.aline = line
            if taken or i.haspc:
                self.hi += FLASH_LINE
        # data reads from flash
        if is_load(i):
            addr = i.lit if i.pcrel else daddr
            if addr is None and i.mbase == "r13":
                addr = 0x20000000  # SP-based: the stack, in RAM
            if addr is None:
                self.unknown_reads += 1
            if addr is None or FLASH_LO <= addr < FLASH_HI:
                # each word its own flash access (no data buffer without the ART)
                words = i.nlist if k in ("ldm", "vlm") else 2 if k == "ldd" or i.nlist == 2 else 1
                self.flash_reads += 1
                self.hi += FLASH_WS * words
                for w in range(words):
                    if addr is None or not self._lru(self.dcache, (addr + 4 * w) // LINE, 8):
                        self.art += FLASH_WS
                self.line = None
        self.n += 1
        self.prev = i

    def finish(self):
        """The call is complete when its last division is (lower)."""
        self.lo = max(self.lo, self.fpu_free)
        return self


def _trace_pc(line):
    """PC of a "Trace N: HOST [CS_BASE/PC/FLAGS/CFLAGS] SYM" line."""
    k = line.index("[")
    return int(line[k + 10:k + 18], 16)


def _not_run(line, last_pc):
    """True when line says the TB just logged at last_pc did not run: a
    cpu_io_recompile rewind under -icount, or an exit before the TB."""
    if line.startswith("cpu_io_recompile: rewound execution of TB to "):
        return int(line.rsplit(" ", 1)[1], 16) == last_pc
    if line.startswith("Stopped execution of TB chain before"):
        k = line.index("[")
        return int(line[k + 1:line.index("]", k)], 16) == last_pc
    return False


def read_trace(path):
    """Executed PCs in order: one per Trace line (one instruction per TB with
    -singlestep), without the TBs qemu logged but did not run."""
    pcs = []
    with open(path, "r", errors="replace") as f:
        for line in f:
            if line[0] == "T":
                pcs.append(_trace_pc(line))
            elif pcs and _not_run(line, pcs[-1]):
                pcs.pop()
    return pcs


class Regs:
    """R0..R15 before one instruction, from qemu's -d cpu dump: four lines
    "R00=xxxxxxxx R01=xxxxxxxx R02=xxxxxxxx R03=xxxxxxxx", 13 characters a
    register; parsed only when asked."""
    __slots__ = ("text",)

    def __init__(self):
        self.text = ""

    def __contains__(self, reg):
        n = int(reg[1:])
        return 0 <= n < 16 and len(self.text) >= 13 * n + 12 and self.text[13 * n:13 * n + 4] == "R%02d=" % n

    def __getitem__(self, reg):
        n = int(reg[1:])
        return int(self.text[13 * n + 4:13 * n + 12], 16)


def read_regs(path):
    """(pc, Regs) per instruction the register run logged, in order, without
    the TBs qemu logged but did not run."""
    recs = []
    cur = None
    with open(path, "r", errors="replace") as f:
        for line in f:
            c = line[0]
            if c == "T":
                cur = Regs()
                recs.append((_trace_pc(line), cur))
            elif c == "R" and cur is not None:
                cur.text += line
            elif c == "X":
                cur = None
            elif recs and _not_run(line, recs[-1][0]):
                recs.pop()
                cur = None
    return recs


LOADS = LD1 | {"ldrd", "vldr", "pop", "ldm", "ldmia", "ldmfd", "ldmdb", "ldmea", "vldm", "vldmia", "vldmdb", "vpop"}


def load_address(i, regs):
    """Effective (first) address of a register-based load from the registers
    before it; None when the operands are not understood."""
    if i.mbase not in regs:
        return None
    base = regs[i.mbase]
    if i.kind in ("ldm", "vlm"):
        if i.base in ("ldmdb", "ldmea", "vldmdb"):
            return (base - 4 * i.nlist) & 0xFFFFFFFF
        return base
    ops = i.ops.split("@")[0]
    m = re.search(r"\[([a-z0-9]+)(?:,\s*([^\]]*))?\]", ops)
    if not m:
        return None
    off = m.group(2)
    if off is None:
        return base  # [rn] or post-indexed [rn], #imm: the base itself
    off = off.strip()
    if off.startswith("#"):
        return (base + int(off[1:], 0)) & 0xFFFFFFFF
    om = re.match(r"(-?)([a-z0-9]+)(?:,\s*lsl\s*#(\d+))?$", off)
    if om and regname(om.group(2)) in regs:
        v = regs[regname(om.group(2))] << int(om.group(3) or 0)
        return (base - v if om.group(1) else base + v) & 0xFFFFFFFF
    return None


def is_load(i):
    return i.base in LOADS


def reg_loads(insns):
    """Addresses of the loads whose address needs a register value: base not SP, not PC."""
    return sorted(a for a, i in insns.items() if is_load(i) and i.mbase not in (None, "r13", "r15"))


def segment_markers(insns, funcs):
    """Addresses of the blx in measure() and measure_ctx() (the call between
    the two SysTick reads)."""
    marks = set()
    for name in ("measure", "measure_ctx"):  # the compiler may merge the two (identical code)
        a = funcs.get(name)
        if a is None:
            continue
        while a in insns and insns[a].func == name:
            if insns[a].base == "blx":
                marks.add(a)
            a += insns[a].size
    if not 1 <= len(marks) <= 2:
        raise SystemExit("cyclemodel: expected one blx each in measure() and measure_ctx(), found %d" % len(marks))
    return marks


def wrapper_label(insns, funcs, entry):
    name = insns[entry].func
    if name in ("run_empty", "ctx_empty"):
        return "empty"
    if name == "run_nops":
        return "nops"
    if name == "tick_body":
        return "fw_core_tick"
    a = entry
    while a in insns and insns[a].func == name:
        i = insns[a]
        if i.base in ("bl", "b") and "<sparky_f32_" in i.ops:
            return "sparky_" + i.ops.split("<sparky_f32_", 1)[1].split(">")[0].split("+")[0]
        a += i.size
    return name


def run(elf, trace, ilog, regs_path=None):
    insns, funcs = disassemble(elf)
    marks = segment_markers(insns, funcs)
    pcs = read_trace(trace)
    regs = read_regs(regs_path) if regs_path else None
    want = set(reg_loads(insns)) if regs is not None else set()
    ri = 0
    segs = []  # (label, Model)
    cur = None
    ret_to = None
    bad = 0
    for k, pc in enumerate(pcs):
        i = insns.get(pc)
        if i is None:
            if cur is not None:
                print("cycles-error: executed %08x is not an instruction of the disassembly" % pc)
                bad += 1
            continue
        daddr = None
        if pc in want:
            if ri >= len(regs) or regs[ri][0] != pc:
                raise SystemExit("cyclemodel: the register run diverges from the trace at %08x (record %d)" % (pc, ri))
            if cur is not None:
                daddr = load_address(i, regs[ri][1])
            ri += 1
        if cur is not None and pc == ret_to:
            segs.append((cur_label, cur.finish()))
            cur = None
        if cur is not None:
            nxt = pcs[k + 1] if k + 1 < len(pcs) else None
            try:
                cur.step(i, nxt != pc + i.size, daddr)
            except ValueError as e:
                print("cycles-error: %s" % e)
                bad += 1
        if pc in marks:
            cur = Model()
            cur_label = wrapper_label(insns, funcs, pcs[k + 1])
            ret_to = pc + i.size
    if regs is not None and ri != len(regs):
        print("cycles-error: %d register records left after the trace" % (len(regs) - ri))
        bad += 1
    return segs, bad


def tick_classes(ilog, frames=False):
    """Per scripted tick (in order): (count, class) from the count log; with
    frames, (count, class, frames taken, frames sent, evaluations,
    linearisations) (-1 when not logged)."""
    ticks = []
    with open(ilog) as f:
        for line in f:
            w = line.split()
            if len(w) >= 4 and w[0] == "icount" and w[1] == "fw_core_tick" and w[2].startswith("tick-"):
                t = (int(w[3]), w[4] if len(w) > 4 else "?")
                if frames:
                    kv = dict(x.split("=", 1) for x in w[5:] if "=" in x)
                    t += tuple(int(kv.get(k, -1)) for k in ("rx", "tx", "ev", "lin"))
                ticks.append(t)
    return ticks


# The sustained load at the default rates (1 kHz tick, Telemetry at 100 Hz:
# 6 frames, the heartbeat group at 10 Hz: 8 more), built from the dearest
# scripted tick of each kind: quiet (Q); one frame in, none out, one
# evaluation that linearised (C: a Command with a new setpoint at a new
# configuration); the same without linearising (K: a new setpoint at the kept
# configuration, inverse and clamp only); one frame in, none out, no
# evaluation (P: a Command repeating the setpoint, judged on the kept
# evaluation); 6 frames out and none in (T: Telemetry); 8 out and none in
# (H: the heartbeat group, which never shares a tick with Telemetry at these
# rates: fw_core.c periodic()).  The stages of a tick (frames in,
# evaluation, frames out) add up, so a second with R new setpoints at a new
# configuration is
#   without a Command stream:  1000 Q + R (C - Q) + 100 (T - Q) + 10 (H - Q)
#   with a Command every tick, the others repeating the setpoint:
#                              1000 P + R (C - P) + 100 (T - Q) + 10 (H - Q)
#   a new setpoint every tick, the others at the kept configuration:
#                              1000 K + R (C - K) + 100 (T - Q) + 10 (H - Q)
SHARE_HZ = 168e6
SHARE_RATES = (10, 100, 1000)


def sustained_share(tms, ticks_f):
    def worst(pred):
        ms = [m for m, t in zip(tms, ticks_f) if pred(t)]
        if not ms:
            return None
        return max(m.lo for m in ms), max(m.hi for m in ms), max(m.art for m in ms)
    q = worst(lambda t: t[1] == "quiet")
    c = worst(lambda t: t[2] == 1 and t[3] == 0 and t[4] == 1 and t[5] == 1)
    kc = worst(lambda t: t[2] == 1 and t[3] == 0 and t[4] == 1 and t[5] == 0)
    p = worst(lambda t: t[2] == 1 and t[3] == 0 and t[4] == 0)
    tl = worst(lambda t: t[2] == 0 and t[3] == 6)
    h = worst(lambda t: t[2] == 0 and t[3] == 8)
    if None in (q, c, kc, p, tl, h):
        return None
    budget = 0.02 * SHARE_HZ
    cases = []
    for tag, name, base in (("none", "no Command stream", q),
                            ("stream", "a Command every tick, the others repeating the setpoint", p),
                            ("every", "a new setpoint every tick, the others at the kept configuration", kc)):
        def per_second(r, k):
            return 1000 * base[k] + r * (c[k] - base[k]) + 100 * (tl[k] - q[k]) + 10 * (h[k] - q[k])
        rows = [(r, [per_second(r, k) for k in range(3)]) for r in SHARE_RATES]
        # the most new configurations a second within 2 % (at most one a
        # tick); -1 when even none is within it
        rmax = [-1 if per_second(0, k) > budget else
                max(0, min(1000, int((budget - per_second(0, k)) // (c[k] - base[k])))) if c[k] > base[k] else 1000
                for k in range(3)]
        cases.append((tag, name, rows, rmax))
    return (q, c, kc, p, tl, h), cases


def summaries(ilog):
    s = {}
    with open(ilog) as f:
        for line in f:
            w = line.split()
            if len(w) >= 3 and w[0] == "icount-summary":
                s[w[1]] = int(w[2])
    return s


def synthetic(lines, base=0x08000000):
    """Insns from "mnemonic operands" lines laid out from base (2 or 4 bytes by
    the .w suffix or the usual Thumb-2 width), for the calibration."""
    out = []
    a = base
    for text in lines:
        mnem, _, ops = text.partition(" ")
        i = Insn()
        i.addr, i.mnem, i.ops, i.func = a, mnem, ops.strip(), "calibration"
        i.size = 4 if mnem.endswith(".w") or mnem.startswith("v") or mnem in ("udiv", "sdiv") else 2
        decode(i)
        out.append(i)
        a += i.size
    return out


def model_of(stream):
    m = Model()
    for k, i in enumerate(stream):
        nxt = stream[k + 1].addr if k + 1 < len(stream) else i.addr + i.size
        m.step(i, nxt != i.addr + i.size, 0x20000000)  # data in RAM
    return m.finish()


def calibration(nops_seg):
    """(text, lower, expected lower, upper) of known streams: the traced run_nops,
    and synthetic straight runs through the same classifier and model."""
    rows = []
    if nops_seg is not None:
        rows.append(("run_nops (traced: 200 nop + bx lr)", nops_seg.lo, 200 + 2, nops_seg.hi))
    n = 8
    cases = [
        ("%d x nop" % n, ["nop"] * n, n),
        ("%d x vdiv.f32 (dependent)" % n, ["vdiv.f32 s0, s0, s1"] * n, 14 * n),
        ("%d x vsqrt.f32" % n, ["vsqrt.f32 s0, s1"] * n, 14 * n),
        ("vdiv.f32 + 13 x add + vadd (overlap)", ["vdiv.f32 s0, s0, s1"] + ["adds r0, #1"] * 13 + ["vadd.f32 s2, s2, s3"],
         14 + 1),
        ("%d x ldr, independent (pipelined)" % n, ["ldr r0, [r1, #0]"] * n, 2 + (n - 1)),
        ("%d x ldr, each the next one's base" % n, ["ldr r1, [r1, #0]"] * n, 2 * n),
        ("%d x str" % n, ["str r0, [r1, #0]"] * n, n),
        ("%d x vldr.32 (pipelined)" % n, ["vldr s0, [r1, #0]"] * n, 2 + (n - 1)),
        ("push {r4-r7, lr} (1+N)", ["push {r4, r5, r6, r7, lr}"], 6),
        ("%d x udiv" % n, ["udiv r0, r1, r2"] * n, 2 * n),
        ("%d x vmla.f32" % n, ["vmla.f32 s0, s1, s2"] * n, 3 * n),
        ("%d x vmov r0, s0 / vmov r0, r1, d0" % n, ["vmov r0, s0", "vmov r0, r1, d0"] * (n // 2), 3 * (n // 2)),
    ]
    for name, lines, want in cases:
        m = model_of(synthetic(lines))
        rows.append((name, m.lo, want, m.hi))
    return rows


def archive_ranges(mapfile):
    """[lo, hi) of the code input sections the linker took from archives
    (libc.a(...), libgcc.a(...)), from the map file."""
    out = []
    live = False
    pending = None
    sec = re.compile(r"^ (\.text\S*)(?:\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*))?$")
    cont = re.compile(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$")
    with open(mapfile) as f:
        for line in f:
            if line.startswith("Linker script and memory map"):
                live = True
                continue
            if not live:
                continue
            m = sec.match(line.rstrip("\n"))
            if m:
                pending = None if m.group(2) else True
                if m.group(2):
                    a, n, obj = int(m.group(2), 16), int(m.group(3), 16), m.group(4)
                    if n and ".a(" in obj:
                        out.append((a, a + n))
                continue
            if pending:
                m = cont.match(line.rstrip("\n"))
                if m:
                    a, n, obj = int(m.group(1), 16), int(m.group(2), 16), m.group(3)
                    if n and ".a(" in obj:
                        out.append((a, a + n))
                pending = None
    return out


def rng(a, b):
    return "%d" % a if a == b else "%d..%d" % (a, b)


def main(argv):
    if len(argv) in (3, 4) and argv[1] == "--filter":
        # qemu -dfilter ranges of the register-based loads, for the register
        # run; with the map, not those of archive members (newlib's printf
        # runs outside the measured calls, and each dumped load costs qemu
        # time): a load left out is charged as a flash read, never as RAM.
        insns, _ = disassemble(argv[2])
        skip = archive_ranges(argv[3]) if len(argv) == 4 else []
        loads = [a for a in reg_loads(insns) if not any(lo <= a < hi for lo, hi in skip)]
        print(",".join("0x%x+%d" % (a, insns[a].size) for a in loads))
        return 0
    if len(argv) == 3 and argv[1] == "--code-filter":
        # qemu -dfilter ranges of the flash outside the archive members: the
        # instruction trace without newlib's printf halves the run; a measured
        # call reaching into an archive would then miss instructions, which
        # the comparison with the count log reports.
        out, a = [], FLASH_LO
        for lo, hi in sorted(archive_ranges(argv[2])):
            if lo > a:
                out.append((a, lo))
            a = max(a, hi)
        out.append((a, FLASH_HI))
        print(",".join("0x%x..0x%x" % (lo, hi - 1) for lo, hi in out))
        return 0
    if len(argv) >= 2 and argv[1] == "--calibrate":
        bad = 0
        for name, lo, want, hi in calibration(None):
            ok = lo == want
            bad += not ok
            print("cycles-calibration %-40s lower %5d (expected %5d) upper %5d %s" % (name, lo, want, hi,
                                                                                       "ok" if ok else "WRONG"))
        return 1 if bad else 0
    if len(argv) < 4:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    elf, trace, ilog = argv[1:4]
    regs_path = argv[5] if len(argv) > 5 and argv[4] == "--regs" else None
    segs, bad = run(elf, trace, ilog, regs_path)
    counts = summaries(ilog)
    ticks = tick_classes(ilog)
    by = OrderedDict()
    for label, m in segs:
        by.setdefault(label, []).append(m)
    fails = []
    # The trace must give section 5's counts: segment = count + the empty
    # wrapper's return.  One instruction either way is SysTick's, not the
    # trace's: where an icount slice of qemu ends at the measured call
    # ("Stopped execution of TB chain" before the blx), the count read off
    # SysTick can differ by one; the trace is the instructions themselves.
    off_by_one = []

    def agree(what, traced, counted):
        if traced - 1 == counted:
            return
        if abs(traced - 1 - counted) == 1:
            off_by_one.append("%s (traced %d, counted %d + 1)" % (what, traced, counted))
        else:
            fails.append("%s: traced %d instructions, counted %d + 1" % (what, traced, counted))

    for name, ms in by.items():
        if name in ("empty", "nops", "fw_core_tick"):
            continue
        if name not in counts:
            fails.append("%s traced but not in the count log" % name)
            continue
        for m in ms:
            agree(name, m.n, counts[name])
    for name in counts:
        if name != "fw_core_tick" and name not in by:
            fails.append("%s counted but not traced" % name)
    tms = by.get("fw_core_tick", [])
    if len(tms) != len(ticks):
        fails.append("%d ticks traced, %d in the count log" % (len(tms), len(ticks)))
    else:
        for t, (m, (cnt, _)) in enumerate(zip(tms, ticks)):
            agree("tick %d" % t, m.n, cnt)
    print("model (Cortex-M4 TRM r0p1 cycle counts per executed instruction, objdump of the traced ELF):")
    print("  lower: smallest documented counts, zero-wait-state fetch (ART hits): taken branch 1+P, P=1; LDR/VLDR")
    print("    single 2, 1 when pipelined behind a load/store single not producing its base; STR 1; SDIV/UDIV 2;")
    print("    IT 0 when folded (after a 16-bit instruction); inside an IT block at most 1 (condition may fail);")
    print("    VDIV/VSQRT 14 with the 13 after issue overlapping the integer instructions that follow")
    print("  upper: largest documented counts: P=3; loads 2, +1 if the base was written by the instruction before,")
    print("    +1 if PC-relative; stores 2; SDIV/UDIV 12; IT 1; VDIV/VSQRT 14 serial; plus flash at 5 wait states,")
    print("    no ART, nothing overlapped: +6 per 128-bit line the fetch moves to, +6 per taken branch (a started")
    print("    sequential prefetch finishes first), +5 per word read from flash (addresses from a register dump)")
    print("  art (information): the upper model with the ART's 64-line instruction and 8-line data caches,")
    print("    simulated fully associative LRU (RM0090 gives the sizes, not the organisation), empty at each call")
    print("  not modelled: the scripted ticks run the self-test's fake HAL (RAM rings); on the board the bxCAN")
    print("    register accesses (APB1 at 42 MHz) and interrupts add cycles beyond this bracket")
    print("calibration (expected = the TRM's figure for the stream; the same classifier and model):")
    for name, lo, want, hi in calibration(by.get("nops", [None])[0]):
        ok = lo == want
        if not ok:
            fails.append("calibration %s: lower %d, expected %d" % (name, lo, want))
        print("  cycles-calibration %-40s lower %5d (expected %5d)  upper %5d  %s" % (name, lo, want, hi,
                                                                                       "ok" if ok else "WRONG"))
    print("per call of each HOT function (instructions = section 5's count + the wrapper's return; min..max over")
    print("the inputs: the flash reads differ where invalid inputs select a constant; cycles at 168 MHz):")
    print("  %-32s %6s %13s %13s %6s  %s" % ("function (sparky_...)", "instr", "lower", "upper", "art", "flash reads"))
    for name, ms in by.items():
        if name in ("empty", "nops", "fw_core_tick"):
            continue
        print("  cycles-call %-20s %6d %13s %13s %6d  %s" % (
            name[len("sparky_"):] if name.startswith("sparky_") else name, max(m.n for m in ms),
            rng(min(m.lo for m in ms), max(m.lo for m in ms)), rng(min(m.hi for m in ms), max(m.hi for m in ms)),
            max(m.art for m in ms), rng(min(m.flash_reads for m in ms), max(m.flash_reads for m in ms))))
    if len(tms) == len(ticks) and tms:
        print("fw_core_tick per class over the scripted ticks (budget 3360 cycles):")
        for cls in ("quiet", "sending-only", "receiving", "burst", "boot", "push", "?"):
            ms = [m for m, (_, c) in zip(tms, ticks) if c == cls]
            if not ms:
                continue
            lo_max = max(m.lo for m in ms)
            hi_max = max(m.hi for m in ms)
            print("  cycles-tick %-12s %3d ticks  instr %11s  lower %11s  upper %11s  art <= %6d" % (
                cls, len(ms), rng(min(m.n for m in ms), max(m.n for m in ms)),
                rng(min(m.lo for m in ms), lo_max), rng(min(m.hi for m in ms), hi_max), max(m.art for m in ms)))
            print("cycles-verdict %s %d %d" % (cls, lo_max, hi_max))
        ticks_f = tick_classes(ilog, frames=True)
        share = sustained_share(tms, ticks_f)
        if share is None:
            print("sustained load: not built (the count log lacks a tick of one of the kinds it needs: quiet;")
            print("  one frame in and none out, with and without an evaluation; 6 or 8 frames out, none in)")
        else:
            (q, c, kc, p, tl, h), cases = share
            print("sustained load at 1 kHz (Telemetry 100 Hz, heartbeat group 10 Hz), from the dearest scripted tick")
            print("of each kind (cycles lower/upper/art): quiet %d/%d/%d, a Command with a new setpoint at a new" % q)
            print("configuration %d/%d/%d, a new setpoint at the kept configuration %d/%d/%d, a Command repeating" % (c + kc))
            print("the setpoint %d/%d/%d, Telemetry out %d/%d/%d, the heartbeat group out %d/%d/%d;" % (p + tl + h))
            print("a second with R new setpoints at a new configuration = 1000 base + R (new - base) + 100 (Telemetry")
            print("- quiet) + 10 (heartbeat group - quiet), base the quiet tick, the repeating one (a Command every tick) or")
            print("the kept-configuration one (a new setpoint every tick):")
            for tag, name, rows, rmax in cases:
                for r, per_s in rows:
                    print("  cycles-share %-6s new %4d/s   lower %5.2f %%   upper %5.2f %%   art %5.2f %%   (%s)" % (
                        tag, r, 100 * per_s[0] / SHARE_HZ, 100 * per_s[1] / SHARE_HZ, 100 * per_s[2] / SHARE_HZ,
                        name))
                print("  cycles-share-max %-6s lower %d upper %d art %d   (new configurations/s within 2 %% of %d MHz, -1: not even 0; %s)" % (
                    tag, rmax[0], rmax[1], rmax[2], SHARE_HZ / 1e6, name))
        # Each tick that is not quiet, by its scripted index (the report keeps
        # these lines in cycles-per-tick.txt, beside the report).
        for t, (m, (_, cls, rx, tx, ev, lin)) in enumerate(zip(tms, ticks_f)):
            if cls != "quiet":
                print("cycles-each tick-%d %s rx %d tx %d ev %d lin %d instr %d lower %d upper %d art %d" % (
                    t, cls, rx, tx, ev, lin, m.n, m.lo, m.hi, m.art))
    nseg = sum(len(ms) for name, ms in by.items() if name not in ("empty", "nops"))
    unknown = sum(m.unknown_reads for name, ms in by.items() for m in ms)
    print("data reads without a known address (charged as flash reads in upper and art): %d" % unknown)
    print("trace vs count log: %d measured calls traced, %d with the count's instructions exactly%s" % (
        nseg, nseg - len(off_by_one), "" if not off_by_one else ", %d one off (SysTick at an icount slice end): %s" % (
            len(off_by_one), "; ".join(off_by_one[:4]))))
    for f in fails:
        print("cycles-check FAILED: %s" % f)
    if bad:
        print("cycles-check FAILED: %d traced instructions without a cycle class or a disassembly" % bad)
    print("cycles-check: %s" % ("PASS" if not fails and not bad else "FAIL"))
    return 1 if fails or bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
