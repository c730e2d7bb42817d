;; The pose prior's mixture kernel (web/src/ik/mix_kernel.ts says where it is used and why):
;;
;;   out[r · (width + 1) + c] = Σ_{t < count} w[j_t] · tables[j_t · size + q],  j_t = active[t]
;;
;; for each segment r < segments and c < width − r, q counting the entries segment after
;; segment (the upper trapezoid of a row-major matrix of `width` columns, packed row by
;; row), two entries per f64x2 instruction. Clusters go four at a time; a short last group
;; is padded with the last active row at weight 0, and the first group stores its first
;; product rather than adding it to 0, so every entry is the same products summed in the
;; same order as a plain scalar loop over t, bit for bit (wasm SIMD has no fused
;; multiply-add; the padding can only turn a −0 into +0). Pointers are byte offsets into
;; the exported memory: w [M] f64, active [count] i32, tables [M · size] f64, out f64;
;; entries are 8-byte aligned only (rows of odd length, segments of 60 − r entries).
;; Assembled by `node scripts/build_wasm.mjs` into mix_wasm.ts.
(module
  (memory (export "memory") 1)
  (func (export "mix")
    (param $w i32) (param $act i32) (param $count i32) (param $tables i32) (param $size i32)
    (param $segments i32) (param $width i32) (param $out i32)
    (local $t i32) (local $pad i32) (local $groups i32) (local $rowbytes i32)
    (local $j i32) (local $first i32)
    (local $w0 f64) (local $w1 f64) (local $w2 f64) (local $w3 f64)
    (local $b0 i32) (local $b1 i32) (local $b2 i32) (local $b3 i32)
    (local $x0 v128) (local $x1 v128) (local $x2 v128) (local $x3 v128) (local $acc v128) (local $s f64)
    (local $r i32) (local $ob i32) (local $eb i32) (local $pb i32)
    (local.set $rowbytes (i32.shl (local.get $size) (i32.const 3)))
    (if (i32.gt_s (local.get $count) (i32.const 0))
      (then (local.set $pad (i32.load (i32.add (local.get $act)
              (i32.shl (i32.sub (local.get $count) (i32.const 1)) (i32.const 2)))))))
    (local.set $groups (select (local.get $count) (i32.const 1) (i32.gt_s (local.get $count) (i32.const 0))))
    (block $done (loop $group
      (br_if $done (i32.ge_s (local.get $t) (local.get $groups)))
      (local.set $first (i32.eqz (local.get $t)))
      ;; lane k: cluster active[t + k] with its weight, or the pad row with weight 0
      (local.set $j (select (i32.load (i32.add (local.get $act) (i32.shl (local.get $t) (i32.const 2)))) (local.get $pad)
                      (i32.lt_s (local.get $t) (local.get $count))))
      (local.set $b0 (i32.add (local.get $tables) (i32.mul (local.get $j) (local.get $rowbytes))))
      (local.set $w0 (select (f64.load (i32.add (local.get $w) (i32.shl (local.get $j) (i32.const 3)))) (f64.const 0)
                      (i32.lt_s (local.get $t) (local.get $count))))
      (local.set $j (select (i32.load (i32.add (local.get $act) (i32.shl (i32.add (local.get $t) (i32.const 1)) (i32.const 2)))) (local.get $pad)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 1)) (local.get $count))))
      (local.set $b1 (i32.add (local.get $tables) (i32.mul (local.get $j) (local.get $rowbytes))))
      (local.set $w1 (select (f64.load (i32.add (local.get $w) (i32.shl (local.get $j) (i32.const 3)))) (f64.const 0)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 1)) (local.get $count))))
      (local.set $j (select (i32.load (i32.add (local.get $act) (i32.shl (i32.add (local.get $t) (i32.const 2)) (i32.const 2)))) (local.get $pad)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 2)) (local.get $count))))
      (local.set $b2 (i32.add (local.get $tables) (i32.mul (local.get $j) (local.get $rowbytes))))
      (local.set $w2 (select (f64.load (i32.add (local.get $w) (i32.shl (local.get $j) (i32.const 3)))) (f64.const 0)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 2)) (local.get $count))))
      (local.set $j (select (i32.load (i32.add (local.get $act) (i32.shl (i32.add (local.get $t) (i32.const 3)) (i32.const 2)))) (local.get $pad)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 3)) (local.get $count))))
      (local.set $b3 (i32.add (local.get $tables) (i32.mul (local.get $j) (local.get $rowbytes))))
      (local.set $w3 (select (f64.load (i32.add (local.get $w) (i32.shl (local.get $j) (i32.const 3)))) (f64.const 0)
                      (i32.lt_s (i32.add (local.get $t) (i32.const 3)) (local.get $count))))
      (local.set $x0 (f64x2.splat (local.get $w0)))
      (local.set $x1 (f64x2.splat (local.get $w1)))
      (local.set $x2 (f64x2.splat (local.get $w2)))
      (local.set $x3 (f64x2.splat (local.get $w3)))
      (local.set $r (i32.const 0))
      (local.set $pb (i32.const 0))
      (block $segs_done (loop $seg
        (br_if $segs_done (i32.ge_s (local.get $r) (local.get $segments)))
        ;; out entries r·(width + 1) … (r + 1)·width − 1
        (local.set $ob (i32.add (local.get $out) (i32.shl (i32.mul (local.get $r) (i32.add (local.get $width) (i32.const 1))) (i32.const 3))))
        (local.set $eb (i32.add (local.get $out) (i32.shl (i32.mul (i32.add (local.get $r) (i32.const 1)) (local.get $width)) (i32.const 3))))
        (block $pairs_done (loop $pair
          (br_if $pairs_done (i32.gt_u (i32.add (local.get $ob) (i32.const 16)) (local.get $eb)))
          (local.set $acc (f64x2.mul (local.get $x0) (v128.load align=8 (i32.add (local.get $b0) (local.get $pb)))))
          (if (i32.eqz (local.get $first))
            (then (local.set $acc (f64x2.add (v128.load align=8 (local.get $ob)) (local.get $acc)))))
          (local.set $acc (f64x2.add (local.get $acc) (f64x2.mul (local.get $x1) (v128.load align=8 (i32.add (local.get $b1) (local.get $pb))))))
          (local.set $acc (f64x2.add (local.get $acc) (f64x2.mul (local.get $x2) (v128.load align=8 (i32.add (local.get $b2) (local.get $pb))))))
          (local.set $acc (f64x2.add (local.get $acc) (f64x2.mul (local.get $x3) (v128.load align=8 (i32.add (local.get $b3) (local.get $pb))))))
          (v128.store align=8 (local.get $ob) (local.get $acc))
          (local.set $ob (i32.add (local.get $ob) (i32.const 16)))
          (local.set $pb (i32.add (local.get $pb) (i32.const 16)))
          (br $pair)))
        (if (i32.lt_u (local.get $ob) (local.get $eb))
          (then
            (local.set $s (f64.mul (local.get $w0) (f64.load (i32.add (local.get $b0) (local.get $pb)))))
            (if (i32.eqz (local.get $first))
              (then (local.set $s (f64.add (f64.load (local.get $ob)) (local.get $s)))))
            (local.set $s (f64.add (local.get $s) (f64.mul (local.get $w1) (f64.load (i32.add (local.get $b1) (local.get $pb))))))
            (local.set $s (f64.add (local.get $s) (f64.mul (local.get $w2) (f64.load (i32.add (local.get $b2) (local.get $pb))))))
            (local.set $s (f64.add (local.get $s) (f64.mul (local.get $w3) (f64.load (i32.add (local.get $b3) (local.get $pb))))))
            (f64.store (local.get $ob) (local.get $s))
            (local.set $pb (i32.add (local.get $pb) (i32.const 8)))))
        (local.set $r (i32.add (local.get $r) (i32.const 1)))
        (br $seg)))
      (local.set $t (i32.add (local.get $t) (i32.const 4)))
      (br $group)))
  )
)
