// The subgoal DAG (spec/order.md): subgoals indexed by first appearance (I-8), R_i = every
// subgoal reachable from i (F excluded), the update order (I-6) and the default delta (I-9).
import { GraphError } from "./equations.js";

export const GOAL = "F";
const NAME = /^[A-Za-z_][A-Za-z0-9_]*$/;

function checkName(name) {
  if (typeof name !== "string" || !NAME.test(name)) {
    throw new GraphError(`invalid subgoal name ${JSON.stringify(name)}`);
  }
}

export class SubgoalGraph {
  /** names: subgoals in index order; edges: [upstream, downstream] name pairs (F allowed). */
  constructor(names, edges) {
    names.forEach(checkName);
    if (names.includes(GOAL)) throw new GraphError("F cannot be a subgoal");
    if (new Set(names).size !== names.length) throw new GraphError("duplicate subgoal name");
    const index = new Map(names.map((name, i) => [name, i]));
    const out = names.map(() => new Set()); // direct downstream subgoals
    const toGoal = new Set();
    for (const [u, v] of edges) {
      for (const node of [u, v]) {
        if (node !== GOAL && !index.has(node)) throw new GraphError(`unknown subgoal ${node}`);
      }
      if (u === GOAL) throw new GraphError("edge out of the final goal");
      if (u === v) throw new GraphError(`self-loop on ${u}`);
      const targets = v === GOAL ? toGoal : out[index.get(u)];
      const key = v === GOAL ? index.get(u) : index.get(v);
      if (targets.has(key)) throw new GraphError(`duplicate edge ${u} -> ${v}`);
      targets.add(key);
    }
    this.subgoals = names;
    this.n = names.length;
    this.out = out;
    this.toGoal = toGoal;
    this.downstreamSets = names.map((_, i) => this.#reach(i));
    if (this.downstreamSets.some((r, i) => r.has(i))) throw new GraphError("the graph has a cycle");
    for (let i = 0; i < this.n; i++) {
      const reaches = toGoal.has(i) || [...this.downstreamSets[i]].some((j) => toGoal.has(j));
      if (!reaches) throw new GraphError(`F is unreachable from ${names[i]}`);
    }
    this.order = this.#order();
  }

  #reach(i) {
    const seen = new Set();
    const stack = [...this.out[i]];
    while (stack.length) {
      const j = stack.pop();
      if (!seen.has(j)) {
        seen.add(j);
        stack.push(...this.out[j]);
      }
    }
    return seen;
  }

  /** Repeatedly the lowest-index subgoal whose downstream subgoals are all taken. */
  #order() {
    const taken = new Set();
    const order = [];
    while (order.length < this.n) {
      for (let i = 0; i < this.n; i++) {
        if (!taken.has(i) && [...this.downstreamSets[i]].every((j) => taken.has(j))) {
          taken.add(i);
          order.push(i);
          break;
        }
      }
    }
    return order;
  }

  downstream(i) {
    return [...this.downstreamSets[i]].sort((a, b) => a - b);
  }

  /** I-9: 0.01 * 0.5^k, k the longest chain of subgoals downstream of i. */
  defaultDelta() {
    const depth = [];
    for (const i of this.order) {
      depth[i] = Math.max(0, ...this.downstream(i).map((j) => depth[j] + 1));
    }
    return depth.map((k) => 0.01 * 0.5 ** k);
  }

  /** The subgoal-to-subgoal edges as sorted index pairs. */
  edges() {
    const pairs = this.out.flatMap((targets, i) => [...targets].map((j) => [i, j]));
    return pairs.sort((p, q) => p[0] - q[0] || p[1] - q[1]);
  }

  /** Parse "key1 -> key2 -> F; key3 -> F" ("" or "none": no subgoals). */
  static parse(text) {
    if (typeof text !== "string") throw new GraphError("a graph text must be a string");
    if (["", "none"].includes(text.trim().toLowerCase())) return new SubgoalGraph([], []);
    const names = [];
    const edges = [];
    for (const chain of text.split(/[;\n]/)) {
      if (!chain.trim()) continue;
      const nodes = chain.split("->").map((s) => s.trim());
      for (const node of nodes) {
        if (!node) throw new GraphError("empty subgoal name");
        checkName(node);
        if (node !== GOAL && !names.includes(node)) names.push(node);
      }
      if (nodes.length === 1 && nodes[0] !== GOAL) {
        throw new GraphError(`subgoal ${nodes[0]} stands alone; write ${nodes[0]} -> F`);
      }
      for (let k = 1; k < nodes.length; k++) edges.push([nodes[k - 1], nodes[k]]);
    }
    return new SubgoalGraph(names, edges);
  }
}
