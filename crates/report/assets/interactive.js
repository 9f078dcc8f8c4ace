// gfmswing report: interactive R-X, δ(t), Δω(t), |I|(t) plots (crates/report/src/interactive.rs).
(function(){
"use strict";
var KINDS={rx:{x:"r",y:"x",xl:"R (pu)",yl:"X (pu)",eq:true},d:{x:"t",y:"d",xl:"t (s)",yl:"δ (deg)"},
 w:{x:"t",y:"w",xl:"t (s)",yl:"Δω (pu)"},i:{x:"t",y:"i",xl:"t (s)",yl:"|I| (pu)"}};
function fmt(v){if(v===null||v===undefined)return"—";var a=Math.abs(v);
 return(a!==0&&(a<1e-3||a>=1e5))?v.toExponential(3):v.toPrecision(4).replace(/\.?0+$/,"");}
function ticks(lo,hi,n){var span=hi-lo,step=Math.pow(10,Math.floor(Math.log10(span/n)));
 var err=n/span*step;if(err<=0.15)step*=10;else if(err<=0.35)step*=5;else if(err<=0.75)step*=2;
 var out=[],v=Math.ceil(lo/step)*step;for(;v<=hi+1e-12*span;v+=step)out.push(Math.abs(v)<step*1e-9?0:v);return out;}
function Plot(panel,canvas,data){
 var k=KINDS[canvas.dataset.kind],self=this,dpr=window.devicePixelRatio||1;
 var cw=canvas.clientWidth||560,ch=Math.round(cw*0.75);
 canvas.width=cw*dpr;canvas.height=ch*dpr;canvas.style.height=ch+"px";
 var ctx=canvas.getContext("2d");ctx.scale(dpr,dpr);
 var L=62,R=12,T=14,B=44,pw=cw-L-R,ph=ch-T-B;
 var X=data[k.x],Y=data[k.y];
 function extent(){var x0=Infinity,x1=-Infinity,y0=Infinity,y1=-Infinity;
  function add(x,y){if(x===null||y===null)return;x0=Math.min(x0,x);x1=Math.max(x1,x);y0=Math.min(y0,y);y1=Math.max(y1,y);}
  if(k.eq){data.chars.forEach(function(c){c.pts.forEach(function(p){add(p[0],p[1]);});});
   var cx=(x0+x1)/2,cy=(y0+y1)/2,hx=(x1-x0)*0.7,hy=(y1-y0)*0.7;
   for(var i=0;i<X.length;i++){if(X[i]!==null&&Math.abs(X[i]-cx)<hx*2&&Math.abs(Y[i]-cy)<hy*2)add(X[i],Y[i]);}}
  else for(var j=0;j<X.length;j++)add(X[j],Y[j]);
  var mx=(x1-x0)*0.04||1,my=(y1-y0)*0.06||1;x0-=mx;x1+=mx;y0-=my;y1+=my;
  if(k.eq){var sx=(x1-x0)/pw,sy=(y1-y0)/ph;if(sx>sy){var c=(y0+y1)/2;y0=c-sx*ph/2;y1=c+sx*ph/2;}
   else{var c2=(x0+x1)/2;x0=c2-sy*pw/2;x1=c2+sy*pw/2;}}
  return[x0,x1,y0,y1];}
 var home=extent(),v=home.slice(),cursor=-1;
 function px(x){return L+(x-v[0])/(v[1]-v[0])*pw;}function py(y){return T+(v[3]-y)/(v[3]-v[2])*ph;}
 function line(xs,ys,color,width,dash){ctx.strokeStyle=color;ctx.lineWidth=width;ctx.setLineDash(dash?[6,4]:[]);
  ctx.beginPath();var pen=false;for(var i=0;i<xs.length;i++){if(xs[i]===null||ys[i]===null){pen=false;continue;}
  var a=px(xs[i]),b=py(ys[i]);if(pen)ctx.lineTo(a,b);else{ctx.moveTo(a,b);pen=true;}}ctx.stroke();ctx.setLineDash([]);}
 this.draw=function(){ctx.clearRect(0,0,cw,ch);ctx.fillStyle="#fff";ctx.fillRect(0,0,cw,ch);
  ctx.font="12px sans-serif";ctx.fillStyle="#333";ctx.strokeStyle="#e6e6e6";ctx.lineWidth=1;
  ticks(v[0],v[1],6).forEach(function(t){var a=px(t);ctx.beginPath();ctx.moveTo(a,T);ctx.lineTo(a,T+ph);ctx.stroke();ctx.textAlign="center";ctx.fillText(fmt(t),a,T+ph+16);});
  ticks(v[2],v[3],5).forEach(function(t){var b=py(t);ctx.beginPath();ctx.moveTo(L,b);ctx.lineTo(L+pw,b);ctx.stroke();ctx.textAlign="right";ctx.fillText(fmt(t),L-5,b+4);});
  ctx.textAlign="center";ctx.font="13px sans-serif";ctx.fillText(k.xl,L+pw/2,ch-6);
  ctx.save();ctx.translate(14,T+ph/2);ctx.rotate(-Math.PI/2);ctx.fillText(k.yl,0,0);ctx.restore();
  ctx.save();ctx.beginPath();ctx.rect(L,T,pw,ph);ctx.clip();
  if(k.eq)data.chars.forEach(function(c){line(c.pts.map(function(p){return p[0];}),c.pts.map(function(p){return p[1];}),c.color,1,c.dash);});
  line(X,Y,data.color,2,false);
  if(cursor>=0&&X[cursor]!==null&&Y[cursor]!==null){ctx.fillStyle="#000";ctx.beginPath();ctx.arc(px(X[cursor]),py(Y[cursor]),4.5,0,7);ctx.fill();
   if(!k.eq){ctx.strokeStyle="#999";ctx.beginPath();ctx.moveTo(px(X[cursor]),T);ctx.lineTo(px(X[cursor]),T+ph);ctx.stroke();}}
  ctx.restore();ctx.strokeStyle="#333";ctx.strokeRect(L,T,pw,ph);canvas.dataset.rendered="1";};
 this.setCursor=function(i){cursor=i;self.draw();};
 function nearest(mx,my){var best=-1,bd=Infinity;for(var i=0;i<X.length;i++){if(X[i]===null||Y[i]===null)continue;
  var d=k.eq?Math.hypot(px(X[i])-mx,py(Y[i])-my):Math.abs(px(X[i])-mx);if(d<bd){bd=d;best=i;}}return bd<40?best:-1;}
 var drag=null;
 canvas.addEventListener("mousemove",function(e){var r=canvas.getBoundingClientRect(),mx=e.clientX-r.left,my=e.clientY-r.top;
  if(drag){var dx=(mx-drag[0])/pw*(v[1]-v[0]),dy=(my-drag[1])/ph*(v[3]-v[2]);v=[drag[2][0]-dx,drag[2][1]-dx,drag[2][2]+dy,drag[2][3]+dy];self.draw();return;}
  panel.hover(nearest(mx,my));});
 canvas.addEventListener("mousedown",function(e){var r=canvas.getBoundingClientRect();drag=[e.clientX-r.left,e.clientY-r.top,v.slice()];});
 window.addEventListener("mouseup",function(){drag=null;});
 canvas.addEventListener("mouseleave",function(){panel.hover(-1);});
 canvas.addEventListener("dblclick",function(){v=home.slice();self.draw();});
 canvas.addEventListener("wheel",function(e){e.preventDefault();var r=canvas.getBoundingClientRect();
  var fx=v[0]+(e.clientX-r.left-L)/pw*(v[1]-v[0]),fy=v[3]-(e.clientY-r.top-T)/ph*(v[3]-v[2]);
  var s=e.deltaY>0?1.25:0.8;v=[fx+(v[0]-fx)*s,fx+(v[1]-fx)*s,fy+(v[2]-fy)*s,fy+(v[3]-fy)*s];self.draw();},{passive:false});
 this.draw();}
function Panel(div){var id=div.dataset.id,data=JSON.parse(document.getElementById("data-"+id).textContent);
 var out=div.querySelector(".readout"),plots=[],self=this;
 this.hover=function(i){plots.forEach(function(p){p.setCursor(i);});
  if(i<0)return;out.textContent="t = "+fmt(data.t[i])+" s   R = "+fmt(data.r[i])+" pu   X = "+fmt(data.x[i])+" pu   |I| = "+fmt(data.i[i])+
   " pu   δ = "+fmt(data.d[i])+"°   Δω = "+fmt(data.w[i])+" pu   relay: "+data.states[data.s[i]];};
 div.querySelectorAll("canvas").forEach(function(c){plots.push(new Plot(self,c,data));});}
function init(){document.querySelectorAll("div.iplot").forEach(function(d){new Panel(d);});}
if(document.readyState==="loading")document.addEventListener("DOMContentLoaded",init);else init();
})();
