// Check exp.js against the records of exp-random.c: node exp-random-check.js DIR
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { fma, glibcExp } from "../exp.js";

const doubles = (name) => new Float64Array(readFileSync(join(process.argv[2], name)).buffer.slice(0));
const same = (a, b) => Object.is(a, b) || (Number.isNaN(a) && Number.isNaN(b));

const e = doubles("exp.bin");
let [port, math] = [0, 0];
for (let k = 0; k < e.length; k += 2) {
  if (!same(glibcExp(e[k]), e[k + 1])) port += 1;
  if (!same(Math.exp(e[k]), e[k + 1])) math += 1;
}
console.log(`exp: ${e.length / 2} arguments; exp.js differs on ${port}, Math.exp on ${math}`);
const f = doubles("fma.bin");
let wrong = 0;
for (let k = 0; k < f.length; k += 4) if (!same(fma(f[k], f[k + 1], f[k + 2]), f[k + 3])) wrong += 1;
console.log(`fma: ${f.length / 4} triples; the emulation differs on ${wrong}`);
