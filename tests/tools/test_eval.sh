#!/usr/bin/env bash
# `prolit estimate` and `prolit eval` end to end on a small dataset: outputs exist and parse, the
# same command with 1 and 2 threads gives the same numbers, --baseline passes on the same
# configuration and fails (exit 1, naming the metric) on a deliberately worse one, and options
# that are not available are refused, not ignored.
set -u
source "$(dirname "$0")/check_lib.sh"
cd "$tmp"
"$prolit" generate --scenario "$src/tests/generator/data/small.json" --frames 3 --seed 5 --out ds >/dev/null 2>&1
check "test dataset generated" test -f ds/manifest.json
fast=(--particles 60 --iterations 25)
"$prolit" estimate ds --out est "${fast[@]}" >/dev/null 2>&1
check "estimate writes estimates.json and a BOP results CSV" bash -c "test -f est/estimates.json && head -1 est/bop_results.csv | grep -q '^scene_id,im_id,obj_id,score,R,t,time$'"
check "one CSV row per estimated object" bash -c "[ \$(python3 -c \"import json;print(sum(len(f['objects']) for f in json.load(open('est/estimates.json'))['frames']))\") -eq \$((\$(wc -l <est/bop_results.csv) - 1)) ]"
"$prolit" eval --dataset ds --out r1 --threads 1 "${fast[@]}" >/dev/null 2>&1
"$prolit" eval --dataset ds --out r2 --threads 2 "${fast[@]}" --baseline r1/report.json --tolerance 0 >log 2>&1
rc=$?
check "same configuration against its own baseline exits 0 (rc $rc)" [ "$rc" -eq 0 ]
check "1 and 2 threads give the same pose numbers" bash -c "python3 -c \"import json,sys;a=json.load(open('r1/report.json'));b=json.load(open('r2/report.json'));sys.exit(0 if a['pose']['all']['adds_auc']==b['pose']['all']['adds_auc'] and [i['adds_m'] for i in a['instances']]==[i['adds_m'] for i in b['instances']] else 1)\""
check "the baseline has a meaningful AUC (> 0.3)" python3 -c "import json,sys;sys.exit(0 if json.load(open('r1/report.json'))['pose']['all']['adds_auc'] > 0.3 else 1)"
"$prolit" eval --dataset ds --out r3 --particles 2 --iterations 1 --baseline r1/report.json --tolerance 0.01 >log 2>&1
rc=$?
check "a deliberately worse configuration fails the baseline check naming the metric (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'pooled ADD-S AUC fell' log"
check "--stage1 with something that is no model folder is refused, not ignored" bash -c "! '$prolit' estimate ds --out e2 --stage1 somewhere >log 2>&1 && grep -Eq \"only 'oracle'|expected 'oracle' or a model folder\" log && test ! -e e2"
check "--method pmcl is refused, not ignored" bash -c "! '$prolit' eval --dataset ds --out e3 --method pmcl >log 2>&1 && grep -q \"only 'lit'\" log"
check "estimate on a folder that is neither a frame nor a dataset fails naming it" bash -c "mkdir empty && ! '$prolit' estimate empty --out e4 >log 2>&1 && grep -q 'neither a prolit frame' log"
[ "$fails" -eq 0 ] && echo "all eval checks passed" || echo "$fails eval checks failed"
exit "$fails"
