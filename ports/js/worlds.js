// Key/door grid worlds (spec/worlds.md): the map format and the transition tables.
// State s = (mask * H + y) * W + x, bit b of mask = key keyIds[b] held (keys accumulate, I-10).
// Actions 0 north (y-1), 1 east, 2 south, 3 west. A wall, the boundary or a closed door:
// stay, reward -1. A door opened by a held key is entered (I-16). The goal: +1, terminal.
// A map's '!cost C' (0 without one) is then taken from every reward.
import { MapError } from "./equations.js";

export const ACTIONS = [[0, -1], [1, 0], [0, 1], [-1, 0]];
const CELLS = new Set("#.123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ");
const DOORS = "ABCDEFHIJKLMNOPQRTUVWXYZ"; // A-Z but S (start) and G (goal)
const KEYS = "123456789";

/** Parse the lines of a map file into {rows, width, height, start, goal, keys, doors}. */
export function parseMap(lines) {
  const rows = [];
  const doorSpec = new Map();
  let stepCost = null;
  for (const line of lines.flatMap((l) => l.split(/\r\n|\r|\n/))) {
    if (line.startsWith(";") || !line.trim()) continue;
    if (line.startsWith("!")) {
      if (/[^\S \t]/.test(line)) throw new MapError(`a separator other than space or tab in ${line}`);
      const [word, letter, ...ids] = line.trim().split(/[ \t]+/);
      if (word === "!cost") {
        if (letter === undefined || ids.length) throw new MapError(`expected '!cost C' in ${line}`);
        if (!/^[0-9]+(\.[0-9]+)?$/.test(letter)) throw new MapError(`bad step cost ${letter}`);
        if (stepCost !== null) throw new MapError("'!cost' given twice");
        stepCost = Number(letter); // the nearest binary64, as spec/worlds.md asks
        if (!Number.isFinite(stepCost)) throw new MapError(`step cost ${letter} is not finite`);
        continue;
      }
      if (word !== "!door" || ids.length === 0) throw new MapError(`bad directive ${line}`);
      if (letter.length !== 1 || !DOORS.includes(letter)) throw new MapError(`bad door ${letter}`);
      if (!ids.every((k) => k.length === 1 && KEYS.includes(k))) throw new MapError("bad key id");
      if (doorSpec.has(letter)) throw new MapError(`door ${letter} given twice`);
      doorSpec.set(letter, new Set(ids.map(Number)));
      continue;
    }
    if (![...line].every((ch) => CELLS.has(ch))) throw new MapError(`unknown character in ${line}`);
    if (rows.length && line.length !== rows[0].length) throw new MapError("ragged row");
    rows.push(line);
  }
  if (!rows.length) throw new MapError("the map is empty");
  const found = new Map();
  rows.forEach((row, y) => [...row].forEach((ch, x) => {
    if (!found.has(ch)) found.set(ch, []);
    found.get(ch).push([x, y]);
  }));
  for (const mark of "SG") {
    if ((found.get(mark) ?? []).length !== 1) throw new MapError(`need exactly one ${mark}`);
  }
  const keys = new Map(); // key id -> [x, y]
  for (const digit of KEYS) {
    const cells = found.get(digit) ?? [];
    if (cells.length > 1) throw new MapError(`key ${digit} appears twice`);
    if (cells.length) keys.set(Number(digit), cells[0]);
  }
  const doors = new Map(); // "x,y" -> Set of key ids opening it
  for (const letter of DOORS) {
    if (!found.has(letter)) continue;
    const openers = doorSpec.get(letter) ?? new Set([letter.charCodeAt(0) - 64]);
    if (![...openers].some((k) => keys.has(k))) throw new MapError(`no key opens door ${letter}`);
    for (const [x, y] of found.get(letter)) doors.set(`${x},${y}`, openers);
  }
  for (const letter of doorSpec.keys()) {
    if (!found.has(letter)) throw new MapError(`'!door' line for door ${letter} not on the map`);
  }
  const [start] = found.get("S");
  const [goal] = found.get("G");
  const cost = stepCost ?? 0;
  return { rows, width: rows[0].length, height: rows.length, start, goal, keys, doors, cost };
}

/** The transition tables and the shortest path length of a parsed map. */
export function buildDynamics(grid, maxStates = 1 << 22) {
  const { width: W, height: H } = grid;
  const keyIds = [...grid.keys.keys()].sort((a, b) => a - b);
  const nStates = (1 << keyIds.length) * W * H;
  if (nStates > maxStates) throw new MapError(`${nStates} states > max_states ${maxStates}`);
  const keyAt = new Map([...grid.keys].map(([k, [x, y]]) => [`${x},${y}`, k]));
  const wall = (x, y) => x < 0 || y < 0 || x >= W || y >= H || grid.rows[y][x] === "#";
  const next = new Int32Array(nStates * 4);
  const reward = new Float64Array(nStates * 4);
  const terminal = new Uint8Array(nStates * 4);
  const picked = new Int32Array(nStates * 4);
  for (let mask = 0; mask < 1 << keyIds.length; mask++) {
    const held = new Set(keyIds.filter((_, b) => (mask >> b) & 1));
    for (let y = 0; y < H; y++) {
      for (let x = 0; x < W; x++) {
        const s = (mask * H + y) * W + x;
        ACTIONS.forEach(([dx, dy], a) => {
          const [tx, ty] = [x + dx, y + dy];
          const openers = grid.doors.get(`${tx},${ty}`);
          const k = s * 4 + a;
          if (wall(tx, ty) || (openers && ![...openers].some((id) => held.has(id)))) {
            next[k] = s;
            reward[k] = -1.0;
            return;
          }
          let m = mask;
          const key = keyAt.get(`${tx},${ty}`);
          if (key !== undefined && !held.has(key)) {
            m |= 1 << keyIds.indexOf(key);
            picked[k] = key;
          }
          next[k] = (m * H + ty) * W + tx;
          if (tx === grid.goal[0] && ty === grid.goal[1]) {
            reward[k] = 1.0;
            terminal[k] = 1;
          }
        });
      }
    }
  }
  for (let k = 0; k < reward.length; k++) reward[k] -= grid.cost; // rule 5: r - C, every step
  const start = grid.start[1] * W + grid.start[0];
  return { grid, keyIds, nStates, next, reward, terminal, picked, start, optimalLength: bfs(next, terminal, start) };
}

/** Steps of a shortest path from start into the goal (breadth first). */
function bfs(next, terminal, start) {
  const dist = new Map([[start, 0]]);
  for (let frontier = [start]; frontier.length; ) {
    const after = [];
    for (const s of frontier) {
      for (let a = 0; a < 4; a++) {
        if (terminal[s * 4 + a]) return dist.get(s) + 1;
        const t = next[s * 4 + a];
        if (!dist.has(t)) {
          dist.set(t, dist.get(s) + 1);
          after.push(t);
        }
      }
    }
    frontier = after;
  }
  throw new MapError("the goal is unreachable from the start, even with every key");
}
