/* harness.c - runs a firmware/bench image in simavr and measures it.
 *
 *   glint-bench-avr [--mcu atmega88] [--freq 8000000] [--max-cycles N]
 *                   [--profile N] [--pcs FILE] IMAGE.elf
 *
 * Built and run by firmware/bench-avr.sh (cc -std=gnu11 ... -lsimavr -lelf).
 *
 * What it measures, and how:
 *
 *  cycles   The image raises PB0 (SBI) right before each per-sample
 *           WheelChannel::update() call and clears it (CBI) right after. The
 *           harness hooks PB0's IOPORT irq (avr_irq_register_notify) and reads
 *           avr->cycle on each edge. simavr adds an instruction's cycles after
 *           executing it, so at both edges avr->cycle is the cycle at which the
 *           SBI resp. CBI started: window = fall - rise = SBI (2 cycles) + the
 *           instructions between. The baseline image's window (nothing
 *           between) is the probe's own cost; firmware/bench-avr.sh subtracts
 *           it. Reported per window: count, min, max, sum (exact integers).
 *  stack    (a) the image paints RAM from _end to RAMEND with 0xC5 in .init1;
 *           after the run the lowest address in [_end, RAMEND] that lost the
 *           paint gives stack_paint = RAMEND - lowest + 1 bytes (the number the
 *           bench reports). (b) cross-check: the minimum SP seen between
 *           simavr steps, stack_sp = RAMEND - min SP.
 *  result   the image's `glint_bench_result_record` (symbol looked up in the
 *           ELF with libelf), read from simavr's RAM (avr->data) at the end
 *           and printed in the same format as the host reference.
 *  profile  inside the windows, each simavr step's cycles are charged to the
 *           function (ELF STT_FUNC symbol) that holds the PC, giving "self"
 *           cycles per function over all windows and in the worst window.
 *           (Core code inlined into update() is charged to update().)
 *           (simavr 1.6, Debian 12, runs one instruction per avr_run(), so
 *           the profile and the SP cross-check are per instruction; the edge
 *           timestamps are exact either way.)
 *           --pcs FILE writes the same per instruction address
 *           ("0xADDR cycles_all_windows cycles_worst_window symbol"), which
 *           bench-avr.sh maps to inlined source functions with avr-addr2line.
 *
 * Exit status: 0 ok, 1 usage/ELF error, 2 the image crashed, timed out or left
 * no valid record. */
#include <errno.h>
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_ioport.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_io.h"

#include "bench_result.h"

#define DATA_OFFSET 0x800000u /* avr-ld's address of data space in the ELF */

typedef struct {
  char* name;
  uint32_t addr; /* byte address in flash */
  uint32_t size;
} func_t;

typedef struct {
  func_t* funcs;
  size_t nfuncs;
  int have_result, have_end;
  uint32_t result_addr, result_size; /* data-space address */
  uint32_t end_addr;                 /* _end: first byte above .data/.bss/.noinit */
} elf_info_t;

static int cmp_func(const void* a, const void* b) {
  const func_t* x = a;
  const func_t* y = b;
  return x->addr < y->addr ? -1 : x->addr > y->addr;
}

static int read_symbols(const char* path, elf_info_t* info) {
  memset(info, 0, sizeof(*info));
  if (elf_version(EV_CURRENT) == EV_NONE) return -1;
  int fd = open(path, O_RDONLY);
  if (fd < 0) {
    fprintf(stderr, "harness: cannot open %s: %s\n", path, strerror(errno));
    return -1;
  }
  Elf* elf = elf_begin(fd, ELF_C_READ, NULL);
  if (!elf) {
    fprintf(stderr, "harness: %s: %s\n", path, elf_errmsg(-1));
    close(fd);
    return -1;
  }
  size_t cap = 0;
  Elf_Scn* scn = NULL;
  while ((scn = elf_nextscn(elf, scn)) != NULL) {
    GElf_Shdr sh;
    if (!gelf_getshdr(scn, &sh) || sh.sh_type != SHT_SYMTAB || sh.sh_entsize == 0) continue;
    Elf_Data* d = elf_getdata(scn, NULL);
    size_t n = sh.sh_size / sh.sh_entsize;
    for (size_t i = 0; i < n; ++i) {
      GElf_Sym s;
      if (!gelf_getsym(d, (int)i, &s)) continue;
      const char* name = elf_strptr(elf, sh.sh_link, s.st_name);
      if (!name || !*name) continue;
      if (!strcmp(name, "glint_bench_result_record")) {
        info->have_result = 1;
        info->result_addr = (uint32_t)s.st_value - DATA_OFFSET;
        info->result_size = (uint32_t)s.st_size;
      } else if (!strcmp(name, "_end")) {
        info->have_end = 1;
        info->end_addr = (uint32_t)s.st_value - DATA_OFFSET;
      }
      /* code symbols: C/C++ functions (STT_FUNC) and libgcc/avr-libc assembly
       * entry points (global STT_NOTYPE, often without a size) */
      const int type = GELF_ST_TYPE(s.st_info);
      const int code = type == STT_FUNC ||
                       (type == STT_NOTYPE && GELF_ST_BIND(s.st_info) == STB_GLOBAL &&
                        s.st_shndx != SHN_ABS && s.st_shndx != SHN_UNDEF && name[0] != '.');
      if (code && s.st_value < DATA_OFFSET) {
        if (info->nfuncs == cap) {
          cap = cap ? 2 * cap : 64;
          info->funcs = realloc(info->funcs, cap * sizeof(func_t));
        }
        info->funcs[info->nfuncs].name = strdup(name);
        info->funcs[info->nfuncs].addr = (uint32_t)s.st_value;
        info->funcs[info->nfuncs].size = (uint32_t)s.st_size;
        info->nfuncs++;
      }
    }
  }
  elf_end(elf);
  close(fd);
  qsort(info->funcs, info->nfuncs, sizeof(func_t), cmp_func);
  /* Sizeless symbols extend to the next symbol; of several symbols at one
   * address the first is kept (aliases such as __vector_default /
   * __bad_interrupt collapse into one); overlaps are trimmed. */
  size_t out = 0;
  for (size_t i = 0; i < info->nfuncs; ++i) {
    func_t f = info->funcs[i];
    if (f.size == 0) {
      size_t j = i + 1;
      while (j < info->nfuncs && info->funcs[j].addr == f.addr) ++j;
      f.size = j < info->nfuncs ? info->funcs[j].addr - f.addr : 2;
    }
    if (out > 0 && info->funcs[out - 1].addr == f.addr) {
      continue;
    }
    if (out > 0 && info->funcs[out - 1].addr + info->funcs[out - 1].size > f.addr)
      info->funcs[out - 1].size = f.addr - info->funcs[out - 1].addr;
    info->funcs[out++] = f;
  }
  info->nfuncs = out;
  return 0;
}

/* index of the function holding byte address pc, or nfuncs ("other") */
static size_t func_of(const elf_info_t* info, uint32_t pc) {
  size_t lo = 0, hi = info->nfuncs;
  while (lo < hi) {
    size_t mid = (lo + hi) / 2;
    if (info->funcs[mid].addr <= pc) lo = mid + 1;
    else hi = mid;
  }
  if (lo > 0 && pc < info->funcs[lo - 1].addr + info->funcs[lo - 1].size) return lo - 1;
  return info->nfuncs;
}

typedef struct {
  avr_t* avr;
  int high;
  int errors; /* windows left open at the end */
  uint64_t rise;
  uint64_t n, sum, min, max, argmax;
  uint32_t* windows; /* every window, in call order */
  size_t cap;
} probe_t;

static void on_probe(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  probe_t* p = param;
  if (value && !p->high) {
    p->high = 1;
    p->rise = p->avr->cycle;
  } else if (!value && p->high) {
    p->high = 0;
    uint64_t w = p->avr->cycle - p->rise;
    if (p->n == p->cap) {
      p->cap = p->cap ? 2 * p->cap : 8192;
      p->windows = realloc(p->windows, p->cap * sizeof(uint32_t));
    }
    p->windows[p->n] = (uint32_t)w;
    if (p->n == 0 || w < p->min) p->min = w;
    if (p->n == 0 || w > p->max) {
      p->max = w;
      p->argmax = p->n;
    }
    p->sum += w;
    p->n++;
  }
  /* Same level again (another PORTB write, or the initial clear): no edge. */
}

typedef struct {
  uint64_t cycles;
  size_t idx;
} prof_t;

static int cmp_prof(const void* a, const void* b) {
  const prof_t* x = a;
  const prof_t* y = b;
  return x->cycles < y->cycles ? 1 : x->cycles > y->cycles ? -1 : 0;
}

static void print_profile(const char* label, const elf_info_t* info, const uint64_t* c,
                          uint64_t total, int top) {
  size_t n = info->nfuncs + 1;
  prof_t* p = malloc(n * sizeof(prof_t));
  for (size_t i = 0; i < n; ++i) {
    p[i].cycles = c[i];
    p[i].idx = i;
  }
  qsort(p, n, sizeof(prof_t), cmp_prof);
  for (int i = 0; i < top && (size_t)i < n && p[i].cycles; ++i)
    printf("%s %10llu cycles %5.1f%%  %s\n", label, (unsigned long long)p[i].cycles,
           total ? 100.0 * (double)p[i].cycles / (double)total : 0.0,
           p[i].idx < info->nfuncs ? info->funcs[p[i].idx].name : "(outside any function)");
  free(p);
}

/* simavr's own messages: keep warnings and errors (on stderr), drop its chatter
 * ("Loaded N .text ...") so stdout carries only the harness's report. */
static void quiet_logger(avr_t* avr, const int level, const char* fmt, va_list ap) {
  (void)avr;
  if (level <= LOG_WARNING) vfprintf(stderr, fmt, ap);
}

static void usage(void) {
  fprintf(stderr,
          "usage: glint-bench-avr [--mcu atmega88] [--freq 8000000] [--max-cycles N]"
          " [--profile N] [--pcs FILE] IMAGE.elf\n");
  exit(1);
}

int main(int argc, char** argv) {
  const char* mcu = "atmega88";
  uint32_t freq = 8000000;
  uint64_t max_cycles = 400000000ULL; /* 50 s of AVR time: far beyond the bench */
  int top = 12;
  const char* pcs_path = NULL;
  const char* path = NULL;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--mcu") && i + 1 < argc) mcu = argv[++i];
    else if (!strcmp(argv[i], "--freq") && i + 1 < argc) freq = (uint32_t)strtoul(argv[++i], NULL, 0);
    else if (!strcmp(argv[i], "--max-cycles") && i + 1 < argc) max_cycles = strtoull(argv[++i], NULL, 0);
    else if (!strcmp(argv[i], "--profile") && i + 1 < argc) top = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--pcs") && i + 1 < argc) pcs_path = argv[++i];
    else if (argv[i][0] == '-') usage();
    else if (!path) path = argv[i];
    else usage();
  }
  if (!path) usage();

  elf_info_t info;
  if (read_symbols(path, &info) != 0) return 1;
  if (!info.have_result || info.result_size != sizeof(struct glint_bench_result) ||
      !info.have_end) {
    fprintf(stderr, "harness: %s: no glint_bench_result_record (%u B expected) or no _end symbol\n",
            path, (unsigned)sizeof(struct glint_bench_result));
    return 1;
  }

  avr_global_logger_set(quiet_logger);
  elf_firmware_t fw;
  memset(&fw, 0, sizeof(fw));
  if (elf_read_firmware(path, &fw) != 0) {
    fprintf(stderr, "harness: simavr cannot read %s\n", path);
    return 1;
  }
  avr_t* avr = avr_make_mcu_by_name(mcu);
  if (!avr) {
    fprintf(stderr, "harness: simavr does not know the part '%s'\n", mcu);
    return 1;
  }
  avr_init(avr);
  avr->log = LOG_ERROR;
  fw.frequency = freq;
  avr_load_firmware(avr, &fw);
  avr->frequency = freq;

  probe_t probe;
  memset(&probe, 0, sizeof(probe));
  probe.avr = avr;
  avr_irq_t* pin = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN0);
  if (!pin) {
    fprintf(stderr, "harness: no PORTB irq on %s\n", mcu);
    return 1;
  }
  avr_irq_register_notify(pin, on_probe, &probe);

  const size_t nf = info.nfuncs + 1;
  uint64_t* prof_all = calloc(nf, sizeof(uint64_t));
  uint64_t* prof_cur = calloc(nf, sizeof(uint64_t));
  uint64_t* prof_worst = calloc(nf, sizeof(uint64_t));
  const size_t npc = (size_t)avr->flashend / 2 + 1;
  uint64_t* pc_all = calloc(npc, sizeof(uint64_t));
  uint32_t* pc_cur = calloc(npc, sizeof(uint32_t));
  uint32_t* pc_worst = calloc(npc, sizeof(uint32_t));
  uint64_t worst_seen = 0, windows_seen = 0;
  uint16_t sp_min = 0xFFFF;
  uint64_t steps = 0;
  int state = cpu_Running;

  for (;;) {
    const uint32_t pc = avr->pc;
    const uint64_t c0 = avr->cycle;
    const int in_window = probe.high;
    state = avr_run(avr);
    steps++;
    if (in_window) {
      const uint64_t dc = avr->cycle - c0;
      const size_t f = func_of(&info, pc);
      prof_all[f] += dc;
      prof_cur[f] += dc;
      if (pc / 2 < npc) {
        pc_all[pc / 2] += dc;
        pc_cur[pc / 2] += (uint32_t)dc;
      }
    }
    if (probe.n != windows_seen) { /* a window just closed */
      windows_seen = probe.n;
      const uint64_t w = probe.windows[probe.n - 1];
      if (probe.n == 1 || w > worst_seen) {
        worst_seen = w;
        memcpy(prof_worst, prof_cur, nf * sizeof(uint64_t));
        memcpy(pc_worst, pc_cur, npc * sizeof(uint32_t));
      }
      memset(prof_cur, 0, nf * sizeof(uint64_t));
      memset(pc_cur, 0, npc * sizeof(uint32_t));
    }
    const uint16_t sp = (uint16_t)(avr->data[R_SPL] | (avr->data[R_SPH] << 8));
    if (sp < sp_min) sp_min = sp;
    if (state == cpu_Done || state == cpu_Crashed) break;
    if (avr->cycle > max_cycles) break;
  }

  printf("image=%s\n", path);
  printf("mcu=%s freq=%u ramend=0x%04x end=0x%04x cycles_total=%llu steps=%llu\n", mcu,
         (unsigned)avr->frequency, avr->ramend, info.end_addr,
         (unsigned long long)avr->cycle, (unsigned long long)steps);
  if (state == cpu_Crashed) {
    fprintf(stderr, "harness: %s crashed at pc=0x%04x after %llu cycles\n", path,
            (unsigned)avr->pc, (unsigned long long)avr->cycle);
    return 2;
  }
  if (state != cpu_Done) {
    fprintf(stderr, "harness: %s did not finish within %llu cycles\n", path,
            (unsigned long long)max_cycles);
    return 2;
  }

  /* stack (a): painted region */
  uint32_t lowest = avr->ramend + 1u;
  for (uint32_t a = info.end_addr; a <= avr->ramend; ++a)
    if (avr->data[a] != GLINT_BENCH_STACK_PAINT) {
      lowest = a;
      break;
    }
  const uint32_t stack_paint = avr->ramend + 1u - lowest;
  const uint32_t stack_sp = sp_min <= avr->ramend ? avr->ramend - sp_min : 0;
  printf("stack_paint=%u stack_sp=%u free_above_end=%u\n", stack_paint, stack_sp,
         lowest - info.end_addr);

  printf("windows=%llu window_min=%llu window_max=%llu window_sum=%llu worst_call=%llu"
         " probe_errors=%d\n",
         (unsigned long long)probe.n, (unsigned long long)probe.min,
         (unsigned long long)probe.max, (unsigned long long)probe.sum,
         (unsigned long long)probe.argmax, probe.errors);
  /* calls alternate left (even), right (odd); index i = call/2 */
  for (int w = 0; w < 2; ++w) {
    uint64_t mx = 0, sm = 0, n = 0, arg = 0;
    for (uint64_t k = (uint64_t)w; k < probe.n; k += 2) {
      if (probe.windows[k] > mx) {
        mx = probe.windows[k];
        arg = k / 2;
      }
      sm += probe.windows[k];
      n++;
    }
    printf("wheel=%s windows=%llu window_max=%llu (its call %llu of this wheel) window_sum=%llu\n",
           w ? "R" : "L", (unsigned long long)n, (unsigned long long)mx,
           (unsigned long long)arg, (unsigned long long)sm);
  }
  /* distribution of windows: the slowest few and a coarse histogram */
  {
    uint64_t buckets[8] = {0};
    const uint64_t edges[8] = {0, 50, 100, 150, 200, 300, 480, UINT64_MAX};
    for (uint64_t k = 0; k < probe.n; ++k)
      for (int b = 7; b >= 0; --b)
        if (probe.windows[k] >= edges[b]) {
          buckets[b]++;
          break;
        }
    printf("histogram(window cycles):");
    for (int b = 0; b < 7; ++b) {
      if (b < 6)
        printf(" [%llu,%llu)=%llu", (unsigned long long)edges[b],
               (unsigned long long)edges[b + 1], (unsigned long long)buckets[b]);
      else
        printf(" [%llu,inf)=%llu", (unsigned long long)edges[b], (unsigned long long)buckets[b]);
    }
    printf("\n");
  }

  if (top > 0) {
    print_profile("profile(all windows):", &info, prof_all, probe.sum, top);
    print_profile("profile(worst window):", &info, prof_worst, worst_seen, top);
  }

  if (pcs_path) {
    FILE* f = fopen(pcs_path, "w");
    if (!f) {
      fprintf(stderr, "harness: cannot write %s: %s\n", pcs_path, strerror(errno));
      return 1;
    }
    for (size_t k = 0; k < npc; ++k)
      if (pc_all[k] || pc_worst[k]) {
        const size_t fi = func_of(&info, (uint32_t)(2 * k));
        fprintf(f, "0x%06zx %llu %u %s\n", 2 * k, (unsigned long long)pc_all[k], pc_worst[k],
                fi < info.nfuncs ? info.funcs[fi].name : "?");
      }
    fclose(f);
  }

  struct glint_bench_result r;
  memcpy(&r, avr->data + info.result_addr, sizeof(r));
  glint_bench_result_print(stdout, &r);
  fflush(stdout);
  probe.errors = probe.high;
  if (r.magic != GLINT_BENCH_MAGIC) {
    fprintf(stderr, "harness: %s: result record has no magic (image did not finish)\n", path);
    return 2;
  }
  if (probe.errors || probe.high || probe.n != r.calls) {
    fprintf(stderr, "harness: %s: %llu probe windows but %u update() calls (probe errors %d)\n",
            path, (unsigned long long)probe.n, r.calls, probe.errors);
    return 2;
  }
  return 0;
}
