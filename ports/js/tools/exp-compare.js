// Compare exp implementations with the C library's on "xbits expbits count" lines (hex bits).
// Usage: node ports/js/tools/exp-compare.js FILE   (written by exp_report.py)
import { readFileSync } from "node:fs";
import { glibcExp } from "../exp.js";

const view = new DataView(new ArrayBuffer(8));
const double = (hex) => (view.setBigUint64(0, BigInt(`0x${hex}`)), view.getFloat64(0));
const unfused = (x) => glibcExp(x, (a, b, c) => a * b + c);

const candidates = { "Math.exp": Math.exp, "the port's exp": glibcExp, "glibc's algorithm without fma": unfused };
const differ = Object.fromEntries(Object.keys(candidates).map((k) => [k, [0, 0]]));
for (const line of readFileSync(process.argv[2], "utf8").trim().split("\n")) {
  const [xb, yb, n] = line.split(" ");
  const [x, y] = [double(xb), double(yb)];
  for (const [name, exp] of Object.entries(candidates)) {
    if (!Object.is(exp(x), y)) {
      differ[name][0] += 1;
      differ[name][1] += Number(n);
    }
  }
}
for (const [name, [distinct, calls]] of Object.entries(differ)) {
  console.log(`${name} differs from the C library's exp on ${distinct} distinct arguments (${calls} calls)`);
}
