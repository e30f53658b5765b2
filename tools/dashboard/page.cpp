#include "page.h"

namespace railsan::dashboard {

// The page follows /events: each event is the whole state (the first one too, so a page opened
// mid-run catches up); the histories come only when they grew, and the page keeps its copy.
namespace {

constexpr const char kPage[] = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>railsan dashboard</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font:14px system-ui,sans-serif;margin:0;background:#15171a;color:#e6e6e6}
header{padding:8px 16px;background:#22262b;display:flex;gap:24px;align-items:baseline;flex-wrap:wrap}
header h1{font-size:18px;margin:0}
.k{color:#9aa4ad;margin-right:4px}.v{font-variant-numeric:tabular-nums;font-weight:600}
main{display:grid;grid-template-columns:minmax(300px,3fr) minmax(260px,1fr);gap:16px;padding:16px}
section{background:#1d2024;border-radius:6px;padding:10px 12px}
h2{font-size:14px;margin:0 0 8px;color:#c8d0d8}
canvas{width:100%;image-rendering:pixelated;background:#000;display:block}
table{border-collapse:collapse;width:100%;font-variant-numeric:tabular-nums}
td,th{padding:2px 6px;text-align:right;border-bottom:1px solid #2c3137}th{color:#9aa4ad;font-weight:normal}
td:first-child,th:first-child{text-align:left}
.dead{color:#ff6b6b}.alive{color:#7bd88f}.hot{color:#ffb454}
#conn{font-size:12px}.plots canvas{height:120px;background:#111;margin-bottom:6px}
</style></head><body>
<header><h1>railsan</h1>
<span><span class="k">map</span><span class="v" id="map-name">-</span></span>
<span><span class="k">run</span><span class="v" id="run-id">-</span></span>
<span><span class="k">episode</span><span class="v" id="episode">-</span></span>
<span><span class="k">step</span><span class="v" id="step">-</span><span class="k" id="max-steps"></span></span>
<span><span class="k">clean</span><span class="v" id="clean-fraction">-</span></span>
<span><span class="k">priority left</span><span class="v" id="priority-left">-</span></span>
<span><span class="k">episode reward</span><span class="v" id="total-reward">-</span></span>
<span><span class="k">agents alive</span><span class="v" id="agents-alive">-</span> / <span class="k">lost</span><span class="v" id="agents-lost">-</span></span>
<span id="conn" class="k">connecting...</span></header>
<main><div>
<section><h2>Station: priority (dark red low, yellow high), clean floor grey, wakes tinted by robot</h2><canvas id="map"></canvas></section>
<section class="plots"><h2>Learning curve (per finished episode)</h2>
<div class="k">steps per episode</div><canvas id="plot-steps"></canvas>
<div class="k">team return (sum of rewards)</div><canvas id="plot-return"></canvas>
<div class="k">&epsilon; (mean over agents, NaN skipped)</div><canvas id="plot-epsilon"></canvas>
<div class="k">loss (mean over agents)</div><canvas id="plot-loss"></canvas></section>
</div><div>
<section><h2>Robots</h2><table><thead><tr><th>agent</th><th>cell</th><th>step</th><th>reward</th><th>return</th></tr></thead><tbody id="robots"></tbody></table></section>
<section><h2>Agents (liveliness)</h2><table><thead><tr><th>agent</th><th>policy</th><th>state</th></tr></thead><tbody id="agents"></tbody></table></section>
<section><h2>Server</h2><table><tbody id="server"></tbody></table></section>
<section><h2>Rejected samples by reason</h2><table><tbody id="rejected"></tbody></table></section>
</div></main>
<script>
"use strict";
const palette=["#3fa7ff","#4be04b","#e04be0","#4be0e0","#ffffff","#9b7bff","#7bff9b","#ff7bd2","#00c2a8","#b0b0ff"];
const colour=i=>palette[i%palette.length];
let history={episodes:[],telemetry:[]};
const $=id=>document.getElementById(id);
const fmt=(x,d)=>x===null||x===undefined?"-":Number(x).toFixed(d);
function bytes(b64){const s=atob(b64),a=new Uint8Array(s.length);for(let i=0;i<s.length;i++)a[i]=s.charCodeAt(i);return a;}
function hexRgb(h){return[parseInt(h.substr(1,2),16),parseInt(h.substr(3,2),16),parseInt(h.substr(5,2),16)];}
function ramp(p){const t=Math.max(0,Math.min(1,p));return[120+135*t,30+225*t*t,10];}
function drawMap(s){
  const c=$("map"),g=s.grid,rows=s.map.rows,cols=s.map.cols,px=4;
  if(c.width!==cols*px){c.width=cols*px;c.height=rows*px;}
  const ctx=c.getContext("2d"),img=ctx.createImageData(cols,rows);
  const pr=bytes(g.priority),wk=bytes(g.wake),fr=bytes(g.free),th=g.clean_threshold*255;
  const tints=s.robots.map((r,i)=>hexRgb(colour(i)));
  for(let i=0;i<rows*cols;i++){let rgb;
    if(!fr[i])rgb=[0,0,0];else if(pr[i]>th)rgb=ramp(pr[i]/255);else rgb=[55,55,60];
    if(fr[i]&&wk[i]>0&&tints[wk[i]-1]){const t=tints[wk[i]-1];rgb=[rgb[0]*0.6+t[0]*0.4,rgb[1]*0.6+t[1]*0.4,rgb[2]*0.6+t[2]*0.4];}
    img.data.set([rgb[0],rgb[1],rgb[2],255],i*4);}
  const off=new OffscreenCanvas(cols,rows);off.getContext("2d").putImageData(img,0,0);
  ctx.imageSmoothingEnabled=false;ctx.drawImage(off,0,0,cols*px,rows*px);
  s.robots.forEach((r,i)=>{ctx.strokeStyle=colour(i);ctx.globalAlpha=0.7;ctx.lineWidth=2;ctx.beginPath();
    r.trail.forEach((p,k)=>{const x=(p[1]+0.5)*px,y=(p[0]+0.5)*px;k?ctx.lineTo(x,y):ctx.moveTo(x,y);});ctx.stroke();ctx.globalAlpha=1;
    ctx.fillStyle=colour(i);ctx.beginPath();ctx.arc((r.col+0.5)*px,(r.row+0.5)*px,Math.max(3,(r.footprint_radius_cells+0.5)*px),0,7);ctx.fill();
    ctx.fillStyle="#fff";ctx.font="bold 11px sans-serif";ctx.fillText(String(r.agent_id),(r.col+1.5)*px+2,(r.row+0.5)*px-4);});
}
function plot(id,pts,col){
  const c=$(id),w=c.width=c.clientWidth||400,h=c.height=120,ctx=c.getContext("2d");ctx.clearRect(0,0,w,h);
  const ok=pts.filter(p=>p[1]!==null&&isFinite(p[1]));ctx.fillStyle="#9aa4ad";ctx.font="11px sans-serif";
  if(!ok.length){ctx.fillText("no data yet",8,16);return;}
  let x0=Math.min(...ok.map(p=>p[0])),x1=Math.max(...ok.map(p=>p[0])),y0=Math.min(...ok.map(p=>p[1])),y1=Math.max(...ok.map(p=>p[1]));
  if(x1===x0)x1=x0+1;if(y1===y0){y1+=1;y0-=1;}
  const L=48,B=16,X=x=>L+(x-x0)/(x1-x0)*(w-L-8),Y=y=>h-B-(y-y0)/(y1-y0)*(h-B-8);
  ctx.strokeStyle="#444";ctx.beginPath();ctx.moveTo(L,4);ctx.lineTo(L,h-B);ctx.lineTo(w-4,h-B);ctx.stroke();
  ctx.fillText(Number(y1.toPrecision(3)),2,12);ctx.fillText(Number(y0.toPrecision(3)),2,h-B);
  ctx.fillText("episode "+x0,L,h-3);ctx.fillText(String(x1),w-30,h-3);
  ctx.strokeStyle=col;ctx.lineWidth=1.5;ctx.beginPath();ok.forEach((p,k)=>k?ctx.lineTo(X(p[0]),Y(p[1])):ctx.moveTo(X(p[0]),Y(p[1])));ctx.stroke();
  ok.forEach(p=>{ctx.fillStyle=col;ctx.fillRect(X(p[0])-1.5,Y(p[1])-1.5,3,3);});
}
function meanBy(rows,key){const m=new Map();rows.forEach(t=>{const v=t[key];if(v===null||!isFinite(v))return;
  const e=m.get(t.episode)||[0,0];e[0]+=v;e[1]++;m.set(t.episode,e);});return[...m].sort((a,b)=>a[0]-b[0]).map(([k,e])=>[k,e[0]/e[1]]);}
function drawPlots(){const e=history.episodes;
  plot("plot-steps",e.map(x=>[x.episode,x.steps]),"#3fa7ff");plot("plot-return",e.map(x=>[x.episode,x.total_reward]),"#4be04b");
  plot("plot-epsilon",meanBy(history.telemetry,"epsilon"),"#ffb454");plot("plot-loss",meanBy(history.telemetry,"loss"),"#e04be0");}
function rowsOf(el,rows){$(el).innerHTML=rows.join("");}
function show(s){
  $("run-id").textContent=s.run_id;$("conn").textContent=s.run_ended?"run ended":"live";
  if(!s.map){$("map-name").textContent="waiting for a railsan-server on this domain";return;}
  $("map-name").textContent=s.map.name;$("episode").textContent=s.episode;$("max-steps").textContent=" / "+s.max_steps;
  const f=s.frame;
  $("step").textContent=f?f.step:"-";$("clean-fraction").textContent=f?fmt(f.clean_fraction,4):"-";
  $("priority-left").textContent=f?fmt(f.priority_left,2):"-";$("total-reward").textContent=f?fmt(f.total_reward,3):"-";
  $("agents-alive").textContent=s.agents_alive;$("agents-lost").textContent=s.agents_lost;
  rowsOf("robots",s.robots.map((r,i)=>`<tr data-agent="${r.agent_id}"><td style="color:${colour(i)}">${r.agent_id}</td><td>${r.row},${r.col}</td><td>${r.result_step}</td><td class="reward">${fmt(r.reward,4)}</td><td class="return">${fmt(r.episode_return,3)}</td></tr>`));
  rowsOf("agents",s.agents.map(a=>`<tr><td>${a.agent_id}</td><td>${a.policy.replace(/[<&>]/g,"")}</td><td class="${a.alive?"alive":"dead"}">${a.alive?"alive":"lost"}</td></tr>`));
  const v=s.server;
  if(v){const rt=v.round_trip,mean=rt.count?rt.sum_s/rt.count*1e6:null;
    rowsOf("server",[["steps played",v.steps_played],["steps with missing actions",v.steps_with_missing_actions],["agents alive (server)",v.agents_alive],
      ["agents lost (server)",v.agents_lost],["lockstep round trips",rt.count],["mean round trip (&micro;s)",fmt(mean,0)]].map(([k,x])=>`<tr><td>${k}</td><td>${x}</td></tr>`));
    rowsOf("rejected",Object.entries(v.rejected).map(([k,n])=>`<tr><td>${k}</td><td class="${n?"hot":""}" data-reason="${k}">${n}</td></tr>`));}
  if(s.grid)drawMap(s);
  if(s.episodes){history={episodes:s.episodes,telemetry:s.telemetry};drawPlots();}
}
const es=new EventSource("/events");
es.addEventListener("state",ev=>show(JSON.parse(ev.data)));
es.onerror=()=>{$("conn").textContent="disconnected (retrying)";};
</script></body></html>
)HTML";

}  // namespace

const std::string& page_html() {
  static const std::string page = kPage;
  return page;
}

}  // namespace railsan::dashboard
