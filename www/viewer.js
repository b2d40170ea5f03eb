// WebGL2 view of one mesh: orbit (drag), zoom (wheel), per-vertex colours, a 3-D
// checkerboard or an image carried by "reference" coordinates (for the source its own
// unit-area positions, for the target those of its matched source point: the texture
// transfer), and point picking by ray casting.

const VS = `#version 300 es
in vec3 a_pos;
in vec3 a_nrm;
in vec3 a_col;
in vec3 a_ref;
uniform mat4 u_view;
uniform mat4 u_proj;
out vec3 v_nrm;
out vec3 v_col;
out vec3 v_ref;
out vec3 v_vpos;
void main() {
  vec4 p = u_view * vec4(a_pos, 1.0);
  v_vpos = p.xyz;
  v_nrm = mat3(u_view) * a_nrm;
  v_col = a_col;
  v_ref = a_ref;
  gl_Position = u_proj * p;
}`;

const FS = `#version 300 es
precision highp float;
in vec3 v_nrm;
in vec3 v_col;
in vec3 v_ref;
in vec3 v_vpos;
uniform int u_mode;
uniform float u_scale;
uniform vec3 u_ax;
uniform vec3 u_ay;
uniform sampler2D u_tex;
out vec4 o;
void main() {
  vec3 n = normalize(v_nrm);
  vec3 e = normalize(-v_vpos);
  if (dot(n, e) < 0.0) n = -n;
  vec3 l = normalize(vec3(0.35, 0.55, 1.0));
  float diff = max(dot(n, l), 0.0);
  float spec = pow(max(dot(reflect(-l, n), e), 0.0), 32.0) * 0.15;
  vec3 base;
  if (u_mode == 0) {
    base = v_col;
  } else if (u_mode == 1) {
    vec3 q = floor(v_ref * u_scale);
    float c = mod(q.x + q.y + q.z, 2.0);
    base = mix(vec3(0.96, 0.95, 0.9), vec3(0.16, 0.32, 0.62), c);
  } else if (u_mode == 2) {
    vec2 uv = vec2(dot(v_ref, u_ax), dot(v_ref, u_ay)) * u_scale * 0.25 + 0.5;
    base = texture(u_tex, uv).rgb;
  } else {
    base = vec3(0.78, 0.78, 0.8);
  }
  o = vec4(base * (0.3 + 0.7 * diff) + spec, 1.0);
}`;

const PVS = `#version 300 es
in vec3 a_pos;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_size;
void main() {
  gl_Position = u_proj * u_view * vec4(a_pos, 1.0);
  gl_PointSize = u_size;
}`;

const PFS = `#version 300 es
precision highp float;
uniform vec3 u_color;
out vec4 o;
void main() {
  vec2 d = gl_PointCoord - 0.5;
  float r = length(d);
  if (r > 0.5) discard;
  o = vec4(r > 0.36 ? vec3(0.0) : u_color, 1.0);
}`;

export const MODES = { colour: 0, checker: 1, texture: 2, plain: 3 };

function compile(gl, vs, fs) {
  const prog = gl.createProgram();
  for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const sh = gl.createShader(type);
    gl.shaderSource(sh, src);
    gl.compileShader(sh);
    if (!gl.getShaderParameter(sh, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(sh));
    gl.attachShader(prog, sh);
  }
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
  return prog;
}

// Column-major 4×4 helpers.
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2);
  const nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => {
  const l = Math.hypot(a[0], a[1], a[2]) || 1;
  return [a[0] / l, a[1] / l, a[2] / l];
};

function lookAt(eye, center, up) {
  const f = norm(sub(center, eye));
  const s = norm(cross(f, up));
  const u = cross(s, f);
  return {
    m: new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
      -dot(s, eye), -dot(u, eye), dot(f, eye), 1]),
    f, s, u,
  };
}

export function vertexNormals(pos, tri) {
  const n = new Float32Array(pos.length);
  for (let t = 0; t < tri.length; t += 3) {
    const [i, j, k] = [tri[t] * 3, tri[t + 1] * 3, tri[t + 2] * 3];
    const e1 = [pos[j] - pos[i], pos[j + 1] - pos[i + 1], pos[j + 2] - pos[i + 2]];
    const e2 = [pos[k] - pos[i], pos[k + 1] - pos[i + 1], pos[k + 2] - pos[i + 2]];
    const c = cross(e1, e2); // area-weighted
    for (const v of [i, j, k]) {
      n[v] += c[0];
      n[v + 1] += c[1];
      n[v + 2] += c[2];
    }
  }
  for (let v = 0; v < n.length; v += 3) {
    const l = Math.hypot(n[v], n[v + 1], n[v + 2]) || 1;
    n[v] /= l;
    n[v + 1] /= l;
    n[v + 2] /= l;
  }
  return n;
}

// An image for the texture transfer: a labelled grid, asymmetric so that a mirrored
// map shows as mirrored letters.
export function makeTextureImage() {
  const c = document.createElement('canvas');
  c.width = c.height = 512;
  const g = c.getContext('2d');
  const cols = ['#e8d9b5', '#b9d4e8', '#d8e8b9', '#e8b9c9'];
  for (let i = 0; i < 4; i++) {
    for (let j = 0; j < 4; j++) {
      g.fillStyle = cols[(i + 2 * j) % 4];
      g.fillRect(i * 128, j * 128, 128, 128);
      g.fillStyle = '#223';
      g.font = 'bold 64px sans-serif';
      g.textAlign = 'center';
      g.textBaseline = 'middle';
      g.fillText('FR'[(i + j) % 2] + (i + 4 * j).toString(16).toUpperCase(), i * 128 + 64, j * 128 + 68);
    }
  }
  g.strokeStyle = '#334';
  g.lineWidth = 4;
  for (let i = 0; i <= 512; i += 128) {
    g.beginPath(); g.moveTo(i, 0); g.lineTo(i, 512); g.stroke();
    g.beginPath(); g.moveTo(0, i); g.lineTo(512, i); g.stroke();
  }
  return c;
}

export class Viewer {
  constructor(canvas, camera) {
    this.canvas = canvas;
    this.camera = camera; // {yaw, pitch, zoom}, possibly shared with another viewer
    this.onCamera = null; // called after this viewer moves its camera
    this.onPick = null; // called with a vertex index (or null)
    const gl = canvas.getContext('webgl2', { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error('WebGL2 is not available in this browser');
    this.gl = gl;
    this.prog = compile(gl, VS, FS);
    this.pprog = compile(gl, PVS, PFS);
    this.loc = {};
    for (const u of ['u_view', 'u_proj', 'u_mode', 'u_scale', 'u_ax', 'u_ay', 'u_tex']) {
      this.loc[u] = gl.getUniformLocation(this.prog, u);
    }
    this.ploc = {};
    for (const u of ['u_view', 'u_proj', 'u_size', 'u_color']) this.ploc[u] = gl.getUniformLocation(this.pprog, u);
    this.mode = MODES.colour;
    this.scale = 10;
    this.axes = [[1, 0, 0], [0, 1, 0]];
    this.markers = [];
    this.mesh = null;
    this.dirty = true;
    this.texture = null;
    this.installControls();
    const loop = () => {
      if (this.dirty) this.draw();
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  setTexture(image) {
    const gl = this.gl;
    this.texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, image);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    this.dirty = true;
  }

  buffer(attrib, data, size, type, normalized) {
    const gl = this.gl;
    const loc = gl.getAttribLocation(this.prog, attrib);
    const b = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, size, type, normalized, 0, 0);
    return b;
  }

  // positions: Float32Array (3n), triangles: Uint32Array (3f).
  setMesh(positions, triangles) {
    const gl = this.gl;
    this.dispose();
    const n = positions.length / 3;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const bufs = {
      pos: this.buffer('a_pos', positions, 3, gl.FLOAT, false),
      nrm: this.buffer('a_nrm', vertexNormals(positions, triangles), 3, gl.FLOAT, false),
      col: this.buffer('a_col', new Uint8Array(3 * n).fill(200), 3, gl.UNSIGNED_BYTE, true),
      ref: this.buffer('a_ref', positions, 3, gl.FLOAT, false),
    };
    const ib = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, triangles, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    // Bounding sphere for the camera.
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < positions.length; i += 3) {
      for (let a = 0; a < 3; a++) {
        lo[a] = Math.min(lo[a], positions[i + a]);
        hi[a] = Math.max(hi[a], positions[i + a]);
      }
    }
    const center = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    const radius = Math.max(1e-9, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
    const pointVao = gl.createVertexArray();
    gl.bindVertexArray(pointVao);
    const pb = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, pb);
    const ploc = gl.getAttribLocation(this.pprog, 'a_pos');
    gl.enableVertexAttribArray(ploc);
    gl.vertexAttribPointer(ploc, 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    this.mesh = { n, positions, triangles, vao, bufs, ib, count: triangles.length, center, radius, pointVao, pb };
    this.markers = [];
    this.dirty = true;
  }

  dispose() {
    const gl = this.gl;
    if (!this.mesh) return;
    for (const b of Object.values(this.mesh.bufs)) gl.deleteBuffer(b);
    gl.deleteBuffer(this.mesh.ib);
    gl.deleteBuffer(this.mesh.pb);
    gl.deleteVertexArray(this.mesh.vao);
    gl.deleteVertexArray(this.mesh.pointVao);
    this.mesh = null;
  }

  setColors(rgb) {
    if (!this.mesh) return;
    const gl = this.gl;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.mesh.bufs.col);
    gl.bufferData(gl.ARRAY_BUFFER, rgb, gl.STATIC_DRAW);
    this.dirty = true;
  }

  setReference(xyz) {
    if (!this.mesh) return;
    const gl = this.gl;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.mesh.bufs.ref);
    gl.bufferData(gl.ARRAY_BUFFER, xyz, gl.STATIC_DRAW);
    this.dirty = true;
  }

  setMode(mode, scale, axes) {
    this.mode = mode;
    if (scale) this.scale = scale;
    if (axes) this.axes = axes;
    this.dirty = true;
  }

  // markers: [{vertex, color: [r, g, b] in 0..1}]
  setMarkers(markers) {
    this.markers = markers;
    this.dirty = true;
  }

  view() {
    const m = this.mesh;
    const c = this.camera;
    const dist = (m.radius * 2.7) / c.zoom;
    const cp = Math.cos(c.pitch);
    const eye = [m.center[0] + dist * cp * Math.sin(c.yaw), m.center[1] + dist * Math.sin(c.pitch),
      m.center[2] + dist * cp * Math.cos(c.yaw)];
    const aspect = this.canvas.width / Math.max(1, this.canvas.height);
    const fovy = 0.62;
    const near = Math.max(dist - 2 * m.radius, dist * 0.01);
    return { ...lookAt(eye, m.center, [0, 1, 0]), eye, aspect, fovy, proj: perspective(fovy, aspect, near, dist + 2 * m.radius) };
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
  }

  draw() {
    this.dirty = false;
    const gl = this.gl;
    this.resize();
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0.97, 0.97, 0.98, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    if (!this.mesh) return;
    const v = this.view();
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(this.prog);
    gl.uniformMatrix4fv(this.loc.u_view, false, v.m);
    gl.uniformMatrix4fv(this.loc.u_proj, false, v.proj);
    gl.uniform1i(this.loc.u_mode, this.mode);
    gl.uniform1f(this.loc.u_scale, this.scale);
    gl.uniform3fv(this.loc.u_ax, this.axes[0]);
    gl.uniform3fv(this.loc.u_ay, this.axes[1]);
    if (this.texture) {
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, this.texture);
      gl.uniform1i(this.loc.u_tex, 0);
    }
    gl.bindVertexArray(this.mesh.vao);
    gl.drawElements(gl.TRIANGLES, this.mesh.count, gl.UNSIGNED_INT, 0);
    if (this.markers.length) {
      gl.disable(gl.DEPTH_TEST);
      gl.useProgram(this.pprog);
      gl.uniformMatrix4fv(this.ploc.u_view, false, v.m);
      gl.uniformMatrix4fv(this.ploc.u_proj, false, v.proj);
      gl.uniform1f(this.ploc.u_size, 16 * (window.devicePixelRatio || 1));
      gl.bindVertexArray(this.mesh.pointVao);
      for (const mk of this.markers) {
        const p = this.mesh.positions;
        gl.bindBuffer(gl.ARRAY_BUFFER, this.mesh.pb);
        gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([p[3 * mk.vertex], p[3 * mk.vertex + 1], p[3 * mk.vertex + 2]]), gl.DYNAMIC_DRAW);
        gl.uniform3fv(this.ploc.u_color, mk.color);
        gl.drawArrays(gl.POINTS, 0, 1);
      }
    }
    gl.bindVertexArray(null);
  }

  // The vertex under canvas pixel (x, y) (CSS pixels), or null: the nearest corner of
  // the first triangle the eye ray hits.
  pick(x, y) {
    if (!this.mesh) return null;
    const v = this.view();
    const nx = (2 * x) / this.canvas.clientWidth - 1;
    const ny = 1 - (2 * y) / this.canvas.clientHeight;
    const t = Math.tan(v.fovy / 2);
    const d = norm([
      v.f[0] + nx * t * v.aspect * v.s[0] + ny * t * v.u[0],
      v.f[1] + nx * t * v.aspect * v.s[1] + ny * t * v.u[1],
      v.f[2] + nx * t * v.aspect * v.s[2] + ny * t * v.u[2],
    ]);
    const o = v.eye;
    const p = this.mesh.positions;
    const tri = this.mesh.triangles;
    let best = Infinity;
    let hit = null;
    for (let k = 0; k < tri.length; k += 3) {
      const i = 3 * tri[k];
      const j = 3 * tri[k + 1];
      const l = 3 * tri[k + 2];
      const e1x = p[j] - p[i]; const e1y = p[j + 1] - p[i + 1]; const e1z = p[j + 2] - p[i + 2];
      const e2x = p[l] - p[i]; const e2y = p[l + 1] - p[i + 1]; const e2z = p[l + 2] - p[i + 2];
      const px = d[1] * e2z - d[2] * e2y; const py = d[2] * e2x - d[0] * e2z; const pz = d[0] * e2y - d[1] * e2x;
      const det = e1x * px + e1y * py + e1z * pz;
      if (Math.abs(det) < 1e-18) continue;
      const inv = 1 / det;
      const tx = o[0] - p[i]; const ty = o[1] - p[i + 1]; const tz = o[2] - p[i + 2];
      const u = (tx * px + ty * py + tz * pz) * inv;
      if (u < 0 || u > 1) continue;
      const qx = ty * e1z - tz * e1y; const qy = tz * e1x - tx * e1z; const qz = tx * e1y - ty * e1x;
      const w = (d[0] * qx + d[1] * qy + d[2] * qz) * inv;
      if (w < 0 || u + w > 1) continue;
      const dist = (e2x * qx + e2y * qy + e2z * qz) * inv;
      if (dist > 0 && dist < best) {
        best = dist;
        const bary = [1 - u - w, u, w];
        const c = bary.indexOf(Math.max(...bary));
        hit = tri[k + c];
      }
    }
    return hit;
  }

  installControls() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, moved: false };
      c.setPointerCapture(e.pointerId);
    });
    c.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x;
      const dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 2) drag.moved = true;
      if (!drag.moved) return;
      drag.x = e.clientX;
      drag.y = e.clientY;
      this.camera.yaw -= dx * 0.01;
      this.camera.pitch = Math.max(-1.5, Math.min(1.5, this.camera.pitch + dy * 0.01));
      this.cameraMoved();
    });
    c.addEventListener('pointerup', (e) => {
      if (drag && !drag.moved && this.onPick) {
        const r = c.getBoundingClientRect();
        this.onPick(this.pick(e.clientX - r.left, e.clientY - r.top));
      }
      drag = null;
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.camera.zoom = Math.max(0.3, Math.min(12, this.camera.zoom * Math.exp(-e.deltaY * 0.001)));
      this.cameraMoved();
    }, { passive: false });
    new ResizeObserver(() => { this.dirty = true; }).observe(c);
  }

  cameraMoved() {
    this.dirty = true;
    if (this.onCamera) this.onCamera();
  }
}
