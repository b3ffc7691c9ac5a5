// One learning trial (spec/learner.md) and the greedy rollout of the protocol (spec/protocol.md).
import * as eq from "./equations.js";
import { controlStep } from "./control.js";
import * as ext from "./extensions.js";
import { SplitMix64, epsilonGreedyDraw, softmaxDraw } from "./rng.js";

const CONTROLS = ["on", "off", "c-only", "d-only"];
const SELECTORS = ["softmax", "epsilon-greedy"];

/** A table of nStates rows of 4 actions, stored flat; row(s) is a view. */
class Table {
  constructor(nStates) {
    this.data = new Float64Array(nStates * 4);
  }
  row(s) {
    return this.data.subarray(s * 4, s * 4 + 4);
  }
  rows() {
    const out = [];
    for (let s = 0; s * 4 < this.data.length; s++) out.push(Array.from(this.row(s)));
    return out;
  }
}

/** The greedy path length on Q_A from the start, or null (a loop, or the cap): I-12. */
export function greedyRollout(dyn, q, qSub, c, d, maxSteps) {
  let s = dyn.start;
  const seen = new Set([s]);
  for (let t = 1; t <= maxSteps; t++) {
    const a = eq.argmax(eq.compositeQ(q.row(s), qSub.map((t) => t.row(s)), c, d, false));
    if (dyn.terminal[s * 4 + a]) return t;
    s = dyn.next[s * 4 + a];
    if (seen.has(s)) return null;
    seen.add(s);
  }
  return null;
}

function positiveInt(name, x) {
  if (!Number.isInteger(x) || x < 1) throw new eq.ParameterError(`${name} must be an integer >= 1`);
  return x;
}

/** A seed: a plain integer in 0 .. 2^53 - 1, or a BigInt from {"u64": DECIMAL} (0 .. 2^64 - 1).
 * JSON.parse reads 2^53 + 1 as 2^53, so 2^53 itself is refused: no larger plain seed passes. */
export function seedValue(x) {
  if (typeof x === "bigint") return x;
  if (!Number.isSafeInteger(x) || x < 0) {
    throw new eq.ParameterError(`seed must be an integer in 0 .. 2^53 - 1 or {"u64": DECIMAL}, got ${x}`);
  }
  return BigInt(x);
}

/** Validate the parameters once (LearnConfig.checked of the reference). */
export function checkConfig(p, graph) {
  const episodes = positiveInt("episodes", p.episodes);
  const maxEpisodes = p.max_episodes === null ? episodes : positiveInt("max_episodes", p.max_episodes);
  if (maxEpisodes < episodes) throw new eq.ParameterError("max_episodes must be >= episodes");
  const seed = seedValue(p.seed);
  if (!CONTROLS.includes(p.control)) throw new eq.ParameterError(`unknown control ${p.control}`);
  if (!SELECTORS.includes(p.selector)) throw new eq.ParameterError(`unknown selector ${p.selector}`);
  return {
    episodes,
    maxEpisodes,
    seed,
    alpha: eq.checkAlpha(p.alpha),
    gamma: eq.checkGamma(p.gamma),
    temperature: eq.checkTemperature(p.temperature),
    beta: eq.checkBeta(p.beta),
    delta: eq.checkDeltas(p.delta ?? graph.defaultDelta(), graph.n),
    maxSteps: positiveInt("max_steps", p.max_steps),
    control: p.control,
    selector: p.selector,
    epsilon: eq.interval("epsilon", p.epsilon, 0, 1, false, false),
    judgement: ext.judgementOf(Object.hasOwn(p, "extensions") ? p.extensions : []),
    slip: ext.checkSlip(Object.hasOwn(p, "slip") ? p.slip : 0, "slip"), // E-2 (0: the paper's deterministic moves)
  };
}

/** The key id of each subgoal named keyK (the event "key K picked up"). */
function subgoalKeys(graph, dyn) {
  return graph.subgoals.map((name) => {
    const match = /^key([1-9])$/.exec(name);
    if (!match) throw new eq.GraphError(`subgoal ${name} is not of the form keyK`);
    const k = Number(match[1]);
    if (!dyn.grid.keys.has(k)) throw new eq.GraphError(`no key ${k} on the map`);
    return k;
  });
}

/** Run one trial: each step selects, steps the world, updates Q (3), each Q_i (4), then the control. */
export function runTrial(dyn, graph, params) {
  const cfg = checkConfig(params, graph);
  const keys = subgoalKeys(graph, dyn);
  const n = graph.n;
  const q = new Table(dyn.nStates);
  const qSub = keys.map(() => new Table(dyn.nStates));
  let c = new Array(n).fill(1.0);
  let d = new Array(n).fill(1.0);
  const rng = new SplitMix64(cfg.seed);
  const select =
    cfg.selector === "softmax"
      ? (v, u) => softmaxDraw(v, cfg.temperature, u, false)
      : (v, u) => epsilonGreedyDraw(v, cfg.epsilon, u, false);
  const controlled = n > 0 && cfg.control !== "off";
  const options = { updateC: cfg.control !== "d-only", updateD: cfg.control !== "c-only", check: false };
  options.judgement = cfg.judgement;
  const qF = ext.usesGoal(cfg.judgement) ? new Table(dyn.nStates) : null; // E-1's goal table
  const history = { c: [], d: [], lengths: [] };
  const verdicts = graph.subgoals.map(() => [0, 0]); // E-3: [R_i, H_i] per subgoal
  let steps = 0;
  let firstArrival = null;
  let firstOptimal = null;
  let episode = 0;
  while (episode < cfg.episodes || (firstOptimal === null && episode < cfg.maxEpisodes)) {
    let s = dyn.start;
    for (let t = 0; t < cfg.maxSteps; t++) {
      const qRows = qSub.map((table) => table.row(s));
      const a = select(eq.compositeQ(q.row(s), qRows, c, d, false), rng.uniform());
      // step 2 under E-2 (E-2.1): U' after U, only when p > 0; the world steps with x_t,
      // every table is updated at the chosen a_t with the executed action's outcome
      const x = cfg.slip > 0 ? ext.slippedAction(a, cfg.slip, rng.uniform(), false) : a;
      const k = s * 4 + x;
      const [s2, done, key] = [dyn.next[k], dyn.terminal[k] === 1, dyn.picked[k]];
      const row = q.row(s);
      row[a] = eq.qLearningUpdate(row[a], dyn.reward[k], done ? null : q.row(s2), cfg.alpha, cfg.gamma, false);
      qSub.forEach((table, i) => {
        const r = table.row(s);
        const next = done ? null : table.row(s2);
        r[a] = eq.qLearningUpdate(r[a], key === keys[i] ? 1.0 : 0.0, next, cfg.alpha, cfg.gamma, false);
      });
      if (qF !== null) {
        // step 4b (E-1.1): Q_F by (4) with r_F, after the Q_i; bootstrapped unless terminal
        const rf = qF.row(s);
        rf[a] = eq.qLearningUpdate(rf[a], ext.goalReward(done), done ? null : qF.row(s2), cfg.alpha, cfg.gamma, false);
        options.qF = rf;
      }
      if (controlled) {
        const step = controlStep(row, qRows, c, d, graph, cfg.beta, cfg.delta, options);
        ({ c, d } = step);
        for (const { subgoal, verdict } of step.decisions) {
          // E-3: R_i and H_i; a failed precondition counts in neither
          if (verdict !== "preconditions_failed") verdicts[subgoal][verdict === "harmful" ? 1 : 0] += 1;
        }
      }
      steps += 1;
      s = s2;
      if (done) break;
    }
    episode += 1;
    history.c.push([...c]);
    history.d.push([...d]);
    const length = greedyRollout(dyn, q, qSub, c, d, cfg.maxSteps);
    history.lengths.push(length);
    if (length !== null && firstArrival === null) firstArrival = episode;
    if (length === dyn.optimalLength && firstOptimal === null) firstOptimal = episode;
  }
  return { firstArrival, firstOptimal, steps, history, q, qSub, qF, verdicts, optimalLength: dyn.optimalLength };
}

export { Table };
