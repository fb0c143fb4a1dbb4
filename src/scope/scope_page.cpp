// The scope's page: a state/fault banner, per joint the desired and actual position, the
// tracking error and the torque (against its effort limit) over the last 10 s, and the loop's
// wake-latency histogram. Fed by /events; Chart.js from /chart.js (nothing from the internet).

#include "scope_page.hpp"

namespace ctracc::scope {

const std::string& scope_page_html() {
  static const std::string page = R"html(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ctracc-scope</title>
<style>
 body { font-family: sans-serif; margin: 1em; background: #fafafa; }
 #banner { padding: .6em 1em; font-size: 1.3em; border-radius: 4px; background: #ccc; }
 #banner.ok { background: #cfe8cf; } #banner.faulted { background: #f4b0b0; }
 #banner.down { background: #e0e0e0; color: #555; }
 .row { display: flex; flex-wrap: wrap; gap: 1em; margin-top: 1em; }
 .plot { width: 30em; height: 14em; background: white; padding: .5em; }
 #info { margin-top: .5em; color: #333; }
</style></head>
<body>
<div id="banner" class="down">waiting for ctraccd ...</div>
<div id="info"></div>
<div id="joints"></div>
<div class="row"><div class="plot"><canvas id="latency"></canvas></div></div>
<script src="/chart.js"></script>
<script>
"use strict";
const windowS = 10;
const plots = [];  // per joint: {position, error, torque}
let latency = null;
function lineChart(canvas, labels, yTitle) {
  return new Chart(canvas, {type: 'line',
    data: {datasets: labels.map(l => ({label: l, data: [], pointRadius: 0, borderWidth: 1}))},
    options: {animation: false, parsing: false, normalized: true,
      scales: {x: {type: 'linear', title: {display: true, text: 'loop time, s'}},
               y: {title: {display: true, text: yTitle}}}}});
}
function ensurePlots(joints) {
  if (plots.length === joints.length) return;
  const root = document.getElementById('joints');
  joints.forEach((name, j) => {
    const row = document.createElement('div');
    row.className = 'row';
    row.id = 'joint-' + j;
    const cell = () => { const d = document.createElement('div'); d.className = 'plot';
                         const c = document.createElement('canvas'); d.appendChild(c);
                         row.appendChild(d); return c; };
    plots.push({position: lineChart(cell(), [name + ' q_d', name + ' q'], 'rad'),
                error: lineChart(cell(), [name + ' q_d - q'], 'rad'),
                torque: lineChart(cell(), [name + ' tau', 'effort limit', ''], 'N m')});
    root.appendChild(row);
  });
  latency = new Chart(document.getElementById('latency'), {type: 'bar',
    data: {labels: [], datasets: [{label: 'wake latency: ticks in bucket', data: []}]},
    options: {animation: false}});
}
function push(chart, k, x, y) {
  const d = chart.data.datasets[k].data;
  d.push({x: x, y: y});
  while (d.length && d[0].x < x - windowS) d.shift();
}
function show(s) {
  const banner = document.getElementById('banner');
  if (s.error) { banner.className = 'down'; banner.textContent = 'no reply from ctraccd: ' + s.error; return; }
  ensurePlots(s.joints);
  banner.className = s.fault ? 'faulted' : 'ok';
  banner.textContent = 'state ' + s.state + (s.fault ? ' | FAULT: ' + s.fault.cause +
      (s.fault.joint ? ' on joint ' + s.fault.joint : '') + ' (value ' + s.fault.value +
      ', limit ' + s.fault.limit + ')' : '');
  document.getElementById('info').textContent = 'wake latency p99 ' + (s.wake_p99_ns / 1000).toFixed(1) +
      ' us, overruns ' + s.overruns + ', sample ' + s.sequence;
  const t = s.loop_time_s;
  s.joints.forEach((name, j) => {
    const p = plots[j];
    if (s.qd[j] !== null && s.q[j] !== null) {
      push(p.position, 0, t, s.qd[j]); push(p.position, 1, t, s.q[j]);
      push(p.error, 0, t, s.qd[j] - s.q[j]);
    }
    if (s.tau[j] !== null) push(p.torque, 0, t, s.tau[j]);
    const limit = s.effort_limit_Nm[j];
    if (limit !== null) { push(p.torque, 1, t, limit); push(p.torque, 2, t, -limit); }
    p.position.update(); p.error.update(); p.torque.update();
  });
  const h = s.wake_histogram;
  let below = 0;
  latency.data.labels = h.le_ns.map(e => '< ' + (e / 1000) + ' us').concat(['more']);
  latency.data.datasets[0].data = h.cumulative.map(c => { const n = c - below; below = c; return n; })
      .concat([h.count - below]);
  latency.update();
}
const source = new EventSource('/events');
source.addEventListener('sample', e => show(JSON.parse(e.data)));
source.onerror = () => { const b = document.getElementById('banner'); b.className = 'down';
                         b.textContent = 'ctracc-scope is not answering'; };
</script>
</body></html>
)html";
  return page;
}

}  // namespace ctracc::scope
