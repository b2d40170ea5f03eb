// Synthetic meshes for the browser tests, made here (nothing third-party).

// A bumpy torus as ASCII OFF: nu × nv vertices (nu·nv), 2·nu·nv triangles, closed,
// genus 1. `warp` > 0 deforms it non-rigidly (the tube twists and the ring stretches).
export function makeTorus(nu, nv, warp) {
  const R = 1;
  const lines = [`OFF\n${nu * nv} ${2 * nu * nv} 0`];
  for (let i = 0; i < nu; i++) {
    const u = (2 * Math.PI * i) / nu;
    for (let j = 0; j < nv; j++) {
      const v = (2 * Math.PI * j) / nv + warp * Math.sin(u);
      const r = 0.35 * (1 + 0.12 * Math.sin(3 * u) * Math.cos(2 * v) + 0.08 * Math.cos(5 * u + 1));
      let x = (R + r * Math.cos(v)) * Math.cos(u);
      let y = (R + r * Math.cos(v)) * Math.sin(u);
      let z = r * Math.sin(v);
      if (warp) {
        x *= 1 + 0.25 * warp;
        z += 0.2 * warp * Math.cos(u);
      }
      lines.push(`${x} ${y} ${z}`);
    }
  }
  const id = (i, j) => (i % nu) * nv + (j % nv);
  for (let i = 0; i < nu; i++) {
    for (let j = 0; j < nv; j++) {
      lines.push(`3 ${id(i, j)} ${id(i + 1, j)} ${id(i + 1, j + 1)}`);
      lines.push(`3 ${id(i, j)} ${id(i + 1, j + 1)} ${id(i, j + 1)}`);
    }
  }
  return lines.join('\n') + '\n';
}
