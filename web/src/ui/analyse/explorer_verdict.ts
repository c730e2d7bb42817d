/**
 * The line the explorer panel shows under the style classifier's: the CHMM's reading of the
 * motion on screen (eq. 4.5, the style unknown) and whether its best-fitting style agrees
 * with the classifier's, so a user who restyles a walk sees if it still reads as a walk, and
 * in the style asked for.
 */
import type { ExplorerVerdict } from './analyse_state';

export function verdict_text(verdict: ExplorerVerdict, recognised: { style: string } | null): string {
	if (verdict.error !== null) return `CHMM: cannot classify this motion (${verdict.error})`;
	const parts = [
		`CHMM, style unknown: ${verdict.content} (${(100 * verdict.posterior).toFixed(0)} %), best-fitting style ${verdict.style}`,
	];
	if (verdict.outOfSet) parts.push('unlike any trained content');
	if (recognised !== null) {
		parts.push(
			recognised.style === verdict.style
				? 'agrees with the style classifier'
				: `the style classifier says ${recognised.style}`,
		);
	}
	return parts.join(' — ');
}
