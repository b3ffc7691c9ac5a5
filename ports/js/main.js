// A conformance program: one JSON request a line on stdin, one JSON response a line on stdout
// (the protocol of spec/vectors/README.md). Run: node ports/js/main.js
import { createInterface } from "node:readline";
import * as eq from "./equations.js";
import { controlStep } from "./control.js";
import * as ext from "./extensions.js";
import { SubgoalGraph } from "./graph.js";
import { SplitMix64, epsilonGreedyDraw, outcomeDraw, softmaxDraw, toUniform } from "./rng.js";
import { buildDynamics, parseMap } from "./worlds.js";
import { Table, greedyRollout, runTrial, seedValue } from "./learner.js";

// --- the encoding of the vectors: tagged floats and u64, run-length lists --------------------

class CodecError extends eq.SubgoalError {}

function decode(v) {
  if (Array.isArray(v)) return v.map(decode);
  if (v === null || typeof v !== "object") return v;
  const keys = Object.keys(v);
  if (keys.length === 1 && keys[0] === "float") return parseFloatText(v.float);
  if (keys.length === 1 && keys[0] === "u64") return u64Value(v.u64);
  if (keys.length === 1 && keys[0] === "runs") return v.runs.flatMap(([x, n]) => Array(n).fill(decode(x)));
  return Object.fromEntries(keys.map((k) => [k, decode(v[k])]));
}

function u64Value(text) {
  if (typeof text !== "string" || !/^[0-9]{1,20}$/.test(text) || BigInt(text) >= 2n ** 64n) {
    throw new CodecError(`a u64 must be a decimal string in 0..2^64-1, got ${text}`);
  }
  return BigInt(text);
}

// Where an integer is expected only a plain JSON integer is one: decoded, {"float": "1.0"} is
// the number 1, so the tags are refused on the request as sent (a seed may be a u64 tag).
const INT_FIELDS = {
  slipped_action: ["action"],
  harm_share: ["redundant", "harmful"],
  splitmix64: ["count"],
  trial: ["episodes", "max_steps", "max_episodes"],
  dynamics: ["max_states"],
  greedy_rollout: ["max_steps"],
};

function checkPlainInts(fn, raw) {
  const tagged = (x) => x !== null && typeof x === "object";
  for (const name of INT_FIELDS[fn] ?? []) {
    if (tagged(raw?.[name])) throw new eq.ParameterError(`${name} must be a plain integer`);
  }
  if (tagged(raw?.seed) && !Object.hasOwn(raw.seed, "u64")) {
    throw new eq.ParameterError('seed must be an integer or {"u64": DECIMAL}');
  }
}

// An optional input: absent takes the default; null is a value, refused where a type is asked.
const optional = (i, name, dflt) => (Object.hasOwn(i, name) ? i[name] : dflt);

function flag(i, name) {
  const x = optional(i, name, false);
  if (typeof x !== "boolean") throw new eq.ParameterError(`${name} must be true or false`);
  return x;
}

const SPECIAL = { inf: Infinity, "-inf": -Infinity, nan: NaN };
const parseFloatText = (t) => (t in SPECIAL ? SPECIAL[t] : Number(t));

function floatText(x) {
  if (Number.isNaN(x)) return "nan";
  if (x === Infinity) return "inf";
  if (x === -Infinity) return "-inf";
  return Object.is(x, -0) ? "-0.0" : String(x); // String(-0) is "0"
}

const f = (x) => ({ float: floatText(x) });
const floats = (xs) => Array.from(xs, f);
const u64 = (z) => ({ u64: z.toString() });

// --- the functions of the vectors -------------------------------------------------------------

const graphOf = (g) => new SubgoalGraph(g.subgoals, g.edges);
const world = (lines, maxStates) => buildDynamics(parseMap(lines), maxStates);

function graphOutput(g) {
  return {
    subgoals: g.subgoals,
    downstream: g.subgoals.map((_, i) => g.downstream(i)),
    update_order: g.order,
    edges: g.edges(),
    to_goal: [...g.toGoal].sort((a, b) => a - b),
    default_delta: floats(g.defaultDelta()),
  };
}

function tableOf(dyn, rows) {
  const t = new Table(dyn.nStates);
  t.data.set(rows.flat());
  return t;
}

const rows4 = (flat, map = (x) => x) => {
  const out = [];
  for (let s = 0; s < flat.length; s += 4) out.push(Array.from(flat.subarray(s, s + 4), map));
  return out;
};

const HANDLERS = {
  q_learning_update: (i) => f(eq.qLearningUpdate(i.q_sa, i.reward, i.q_next, i.alpha, i.gamma)),
  composite_q: (i) => floats(eq.compositeQ(i.q, i.q_sub, i.c, i.d)),
  q_tilde: (i) => floats(eq.qTilde(i.q, i.q_sub, i.c, i.d, i.downstream)),
  downstream_greedy_action: (i) => eq.greedy("q_tilde_i", i.q_tilde_i),
  subgoal_greedy_action: (i) => eq.greedy("q_i", i.q_i),
  preconditions_hold: (i) => eq.preconditionsHold(i.q_i, i.q_tilde_i),
  conflict_actions: (i) => eq.conflictActions(i.q_i, i.q_tilde_i),
  is_redundant: (i) => eq.isRedundant(i.q_i, i.q_tilde_i),
  is_harmful: (i) => eq.isHarmful(i.q_i, i.q_tilde_i),
  reduce_c: (i) => f(eq.reduceC(i.c_i, i.beta)),
  d_circ: (i) => f(eq.dCirc(i.q_i, i.q_tilde_i, i.c_i)),
  update_d: (i) => f(eq.updateD(i.d_i, i.d_circ_i, i.delta_i)),
  flush_to_zero: (i) => f(eq.flushToZero(i.x)),
  subgoal_graph: (i) => graphOutput(graphOf(i)),
  parse_graph: (i) => graphOutput(SubgoalGraph.parse(i.text)),
  control_step: (i) => {
    const g = graphOf(i.graph);
    const judgement = optional(i, "judgement", "paper");
    const opts = { updateC: i.update_c, updateD: i.update_d, judgement, qF: i.q_f_s ?? null };
    const r = controlStep(i.q_s, i.q_sub_s, i.c, i.d, g, i.beta, i.delta, opts);
    const decisions = r.decisions.map((x) => ({ ...x, d_circ: x.d_circ === null ? null : f(x.d_circ) }));
    return { c: floats(r.c), d: floats(r.d), decisions };
  },
  splitmix64: (i) => {
    if (!Number.isInteger(i.count) || i.count < 0) throw new eq.ParameterError("count must be an integer >= 0");
    const rng = new SplitMix64(seedValue(i.seed));
    const outputs = Array.from({ length: i.count }, () => rng.nextU64());
    return { outputs: outputs.map(u64), uniforms: outputs.map((z) => f(toUniform(z))), state: u64(rng.state) };
  },
  softmax_draw: (i) => softmaxDraw(i.values, i.temperature, i.u),
  epsilon_greedy_draw: (i) => epsilonGreedyDraw(i.values, i.epsilon, i.u),
  dynamics: (i) => {
    const dyn = world(i.map, i.max_states);
    return {
      width: dyn.grid.width,
      height: dyn.grid.height,
      key_ids: dyn.keyIds,
      n_states: dyn.nStates,
      start: dyn.start,
      optimal_length: dyn.optimalLength,
      next_state: rows4(dyn.next),
      reward: rows4(dyn.reward, f),
      terminal: rows4(dyn.terminal, Boolean),
      picked: rows4(dyn.picked),
    };
  },
  greedy_rollout: (i) => {
    const dyn = world(i.map);
    const qSub = i.q_sub.map((rows) => tableOf(dyn, rows));
    return greedyRollout(dyn, tableOf(dyn, i.q), qSub, i.c, i.d, i.max_steps);
  },
  trial: (i) => {
    const dyn = world(i.map);
    const g = new SubgoalGraph(i.subgoals, i.edges);
    const [tables, verdicts] = [flag(i, "tables"), flag(i, "verdicts")];
    const r = runTrial(dyn, g, i);
    const out = {
      first_arrival: r.firstArrival,
      first_optimal: r.firstOptimal,
      optimal_length: r.optimalLength,
      greedy_lengths: r.history.lengths,
      c: r.history.c.map(floats),
      d: r.history.d.map(floats),
      steps: r.steps,
    };
    if (tables) {
      out.q = r.q.rows().map(floats);
      out.q_sub = r.qSub.map((t) => t.rows().map(floats));
      if (r.qF !== null) out.q_f = r.qF.rows().map(floats);
    }
    if (verdicts) out.verdicts = r.verdicts;
    return out;
  },
  goal_q_tilde: (i) => floats(ext.goalQTilde(i.q_f_s, i.q_sub_s, i.c, i.d, i.downstream)),
  informed_preconditions_hold: (i) => ext.informedPreconditionsHold(i.q_i, i.q_f_tilde_i),
  moved_preconditions_hold: (i) => ext.movedPreconditionsHold(i.q_i, i.q_tilde_i),
  slipped_action: (i) => ext.slippedAction(i.action, i.p, i.u),
  outcome_draw: (i) => outcomeDraw(i.probabilities, i.u),
  harm_share: (i) => {
    const h = ext.harmShare(i.redundant, i.harmful);
    return h === null ? null : f(h);
  },
};

function respond(line) {
  let id = null;
  try {
    const request = JSON.parse(line);
    id = request.id ?? null;
    const handler = HANDLERS[request.function];
    if (!handler) return { id, error: `ProtocolError: unknown function ${request.function}` };
    checkPlainInts(request.function, request.input);
    return { id, output: handler(decode(request.input)) };
  } catch (e) {
    const kind = e instanceof eq.SubgoalError ? e.name : `InternalError: ${e.name}`;
    return { id, error: `${kind}: ${e.message}` };
  }
}

const rl = createInterface({ input: process.stdin, crlfDelay: Infinity });
for await (const line of rl) {
  if (line.trim()) process.stdout.write(JSON.stringify(respond(line)) + "\n");
}
