/**
 * A ground grid built of one segment per cell edge, not one line per row as GridHelper
 * does: software rasterisers (SwiftShader, which headless Chromium uses) drop a line whose
 * ends project far outside the view instead of clipping it, which erased every grid line
 * near the camera.
 *
 *   const grid = new GroundGrid(40, 100);    // 40 × 40 cells of 100 units, centred on the origin
 *   scene.add(grid);
 *   grid.dispose();
 */
import { BufferAttribute, BufferGeometry, Color, LineBasicMaterial, LineSegments } from 'three';

export class GroundGrid extends LineSegments<BufferGeometry, LineBasicMaterial> {
	constructor(cells: number, cellSize: number, center: number, lines: number) {
		const half = (cells / 2) * cellSize;
		const segments = 2 * cells * (cells + 1);
		const position = new Float32Array(segments * 6);
		const color = new Float32Array(segments * 6);
		const centerColor = new Color(center),
			lineColor = new Color(lines);
		let s = 0;
		for (let i = 0; i <= cells; i++) {
			const u = -half + i * cellSize,
				tint = 2 * i === cells ? centerColor : lineColor;
			for (let k = 0; k < cells; k++) {
				const a = -half + k * cellSize,
					b = a + cellSize;
				for (const [x0, z0, x1, z1] of [
					[u, a, u, b],
					[a, u, b, u],
				]) {
					position.set([x0, 0, z0, x1, 0, z1], 6 * s);
					tint.toArray(color, 6 * s);
					tint.toArray(color, 6 * s + 3);
					s++;
				}
			}
		}
		const geometry = new BufferGeometry();
		geometry.setAttribute('position', new BufferAttribute(position, 3));
		geometry.setAttribute('color', new BufferAttribute(color, 3));
		super(geometry, new LineBasicMaterial({ vertexColors: true, toneMapped: false }));
	}

	override dispose(): void {
		this.geometry.dispose();
		this.material.dispose();
	}
}
