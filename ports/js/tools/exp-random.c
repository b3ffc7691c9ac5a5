/* Random arguments with the C library's exp(x) and fma(a, b, c), as raw binary64 records.
 * Build and run (gcc, glibc): cc -O2 -o exp-random exp-random.c -lm && ./exp-random DIR
 * writes DIR/exp.bin (x, exp x) and DIR/fma.bin (a, b, c, fma); check them with
 * node exp-random-check.js DIR. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static uint64_t state = 12345;
static uint64_t next(void) { /* splitmix64 */
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
static double uniform(void) { return (next() >> 11) * 0x1p-53; }

static FILE *open_in(const char *dir, const char *name) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  return fopen(path, "wb");
}

int main(int argc, char **argv) {
  FILE *e = open_in(argc > 1 ? argv[1] : ".", "exp.bin");
  FILE *f = open_in(argc > 1 ? argv[1] : ".", "fma.bin");
  if (!e || !f) return 1;
  for (int i = 0; i < 3000000; i++) {
    double x;
    switch (i % 6) {
      case 0: x = -uniform() * 30.0; break;                        /* softmax arguments */
      case 1: x = -uniform() * 745.5; break;                       /* down to underflow */
      case 2: x = (uniform() * 2 - 1) * 1030.0; break;             /* |x| > 512 cases */
      case 3: x = (uniform() * 2 - 1) * ldexp(1.0, -(int)(uniform() * 60)); break; /* tiny */
      case 4: x = -700.0 - uniform() * 50.0; break;                /* subnormal results */
      default: { uint64_t b = next(); memcpy(&x, &b, 8); if (!isfinite(x)) x = 0.5; }
    }
    double y = exp(x);
    fwrite(&x, 8, 1, e);
    fwrite(&y, 8, 1, e);
  }
  for (int i = 0; i < 2000000; i++) {
    double a = (uniform() * 2 - 1) * ldexp(1.0, (int)(uniform() * 40) - 20);
    double b = (uniform() * 2 - 1) * ldexp(1.0, (int)(uniform() * 40) - 20);
    double c = (i % 2) ? -a * b * (1 + (uniform() - 0.5) * 1e-10) /* near cancellation */
                       : (uniform() * 2 - 1) * ldexp(1.0, (int)(uniform() * 80) - 40);
    double r = fma(a, b, c);
    fwrite(&a, 8, 1, f); fwrite(&b, 8, 1, f); fwrite(&c, 8, 1, f); fwrite(&r, 8, 1, f);
  }
  return fclose(e) || fclose(f);
}
