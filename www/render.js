// WebGL2 rendering of the skinned sprite: the image as a texture on the posed mesh, or a
// heat map of one scalar per vertex (a bone's weight) over it. Positions are image pixels;
// `view` maps them to the canvas: canvasPx = imagePx * scale + offset.

const VERTEX = `#version 300 es
in vec2 a_position;
in vec2 a_uv;
in float a_heat;
uniform vec2 u_canvas;
uniform float u_scale;
uniform vec2 u_offset;
out vec2 v_uv;
out float v_heat;
void main() {
  vec2 px = a_position * u_scale + u_offset;
  gl_Position = vec4(px / u_canvas * 2.0 - 1.0, 0.0, 1.0);
  gl_Position.y = -gl_Position.y;
  v_uv = a_uv;
  v_heat = a_heat;
}`;

const FRAGMENT = `#version 300 es
precision mediump float;
in vec2 v_uv;
in float v_heat;
uniform sampler2D u_image;
uniform float u_heatMix;
out vec4 color;
vec3 ramp(float t) {
  // Dark blue (0) to red (0.5) to yellow (1).
  return clamp(vec3(2.0 * t, 2.0 * t - 1.0, 0.5 - t), 0.0, 1.0) + vec3(0.05, 0.05, 0.2) * (1.0 - t);
}
void main() {
  vec4 texel = texture(u_image, v_uv);
  vec3 heat = ramp(clamp(v_heat, 0.0, 1.0)) * texel.a;
  color = vec4(mix(texel.rgb, heat, u_heatMix), texel.a);
}`;

function compile(gl, type, source) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(shader)}`);
  return shader;
}

export class SpriteRenderer {
  /** Throws when the browser has no WebGL2. */
  constructor(canvas) {
    const gl = canvas.getContext("webgl2", { premultipliedAlpha: true, alpha: true, antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw Object.assign(new Error("this browser has no WebGL2"), { code: "NO_WEBGL2" });
    this.gl = gl;
    this.canvas = canvas;
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(`program: ${gl.getProgramInfoLog(program)}`);
    this.program = program;
    this.loc = {
      position: gl.getAttribLocation(program, "a_position"),
      uv: gl.getAttribLocation(program, "a_uv"),
      heat: gl.getAttribLocation(program, "a_heat"),
      canvas: gl.getUniformLocation(program, "u_canvas"),
      scale: gl.getUniformLocation(program, "u_scale"),
      offset: gl.getUniformLocation(program, "u_offset"),
      heatMix: gl.getUniformLocation(program, "u_heatMix"),
    };
    this.vao = gl.createVertexArray();
    this.buffers = { position: gl.createBuffer(), uv: gl.createBuffer(), heat: gl.createBuffer(), index: gl.createBuffer() };
    this.texture = gl.createTexture();
    this.count = 0;
  }

  /** Uploads the sprite image (an ImageBitmap or canvas), premultiplying its alpha. */
  setImage(source) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, true);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, source);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  /** Sets the mesh topology: UVs and triangle indices (positions come per frame). */
  setMesh({ uvs, indices }) {
    const gl = this.gl;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.uv);
    gl.bufferData(gl.ARRAY_BUFFER, uvs, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(this.loc.uv);
    gl.vertexAttribPointer(this.loc.uv, 2, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.buffers.index);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
    this.count = indices.length;
    this.setHeat(null, uvs.length / 2);
  }

  /** Per-vertex heat values in 0..1, or null for none. */
  setHeat(heat, vertexCount) {
    const gl = this.gl;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.heat);
    gl.bufferData(gl.ARRAY_BUFFER, heat ?? new Float32Array(vertexCount), gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(this.loc.heat);
    gl.vertexAttribPointer(this.loc.heat, 1, gl.FLOAT, false, 0, 0);
    this.heatOn = Boolean(heat);
  }

  /** Draws the mesh at `positions` (image pixels) through `view`. */
  draw(positions, view) {
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT);
    if (!this.count) return;
    gl.useProgram(this.program);
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.position);
    gl.bufferData(gl.ARRAY_BUFFER, positions, gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(this.loc.position);
    gl.vertexAttribPointer(this.loc.position, 2, gl.FLOAT, false, 0, 0);
    gl.uniform2f(this.loc.canvas, this.canvas.width, this.canvas.height);
    gl.uniform1f(this.loc.scale, view.scale);
    gl.uniform2f(this.loc.offset, view.offsetX, view.offsetY);
    gl.uniform1f(this.loc.heatMix, this.heatOn ? 0.85 : 0);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.drawElements(gl.TRIANGLES, this.count, gl.UNSIGNED_INT, 0);
  }
}
