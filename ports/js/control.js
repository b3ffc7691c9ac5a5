// One step of the coefficient control at s_t (the paper's Fig. 3, spec/order.md).
import * as eq from "./equations.js";
import * as ext from "./extensions.js";

/**
 * For i in the update order: Q~_i by (6) from the coefficients as already updated in this
 * step; (9) fails: nothing; A_i(s) empty: redundant, c_i := beta c_i (11); otherwise harmful,
 * d_i towards d° (15)(16). Returns new c, d and one decision per subgoal in update order.
 * opts.judgement (spec/extensions.md): "paper"; "goal" (E-1: Q~^F_i of (E-1.2), on the row
 * opts.qF = Q_F(s, .), in place of Q~_i everywhere); "informed" ((9) as (E-1.3), verdicts on
 * Q~_i); "moved" ((9) as (E-1.4)).
 */
export function controlStep(qS, qSubS, c0, d0, graph, beta, delta, opts = {}) {
  const { updateC = true, updateD = true, check = true, judgement = "paper", qF = null } = opts;
  if (check) {
    eq.checkRows(qS, qSubS, c0, d0);
    if (qSubS.length !== graph.n) throw new eq.ArrayError("q_sub_s rows != subgoals");
    eq.checkBeta(beta);
    eq.checkDeltas(delta, graph.n);
    ext.checkJudgement(judgement, qF, qS);
  }
  const c = Array.from(c0);
  const d = Array.from(d0);
  const decisions = [];
  for (const i of graph.order) {
    const qi = qSubS[i];
    const down = graph.downstreamSets[i];
    const qt = eq.qTilde(judgement === "goal" ? qF : qS, qSubS, c, d, down, false);
    let judged;
    if (judgement === "moved") judged = ext.movedPreconditionsHold(qi, qt, false);
    else if (judgement === "informed") {
      judged = ext.informedPreconditionsHold(qi, ext.goalQTilde(qF, qSubS, c, d, down, false), false);
    } else judged = eq.preconditionsHold(qi, qt, false);
    if (!judged) {
      decisions.push({ subgoal: i, verdict: "preconditions_failed", d_circ: null });
    } else if (eq.conflictActions(qi, qt, false).length === 0) {
      if (updateC) c[i] = eq.reduceC(c[i], beta, false);
      decisions.push({ subgoal: i, verdict: "redundant", d_circ: null });
    } else {
      const dc = eq.dCirc(qi, qt, c[i], false);
      if (updateD) d[i] = eq.updateD(d[i], dc, delta[i], false);
      decisions.push({ subgoal: i, verdict: "harmful", d_circ: dc });
    }
  }
  return { c, d, decisions };
}
