#!/usr/bin/env python3
"""Usage: scripts/function_lengths.py LIMIT DIR...   Lists every function body longer than LIMIT
lines in the C and C++ sources under DIR (build folders skipped) and exits 1 if there is one. A
brace scan, not a parser: comments and string literals are blanked first, and a brace block
counts as a function when its head ends like a parameter list (const, override, noexcept, a
trailing return type or a constructor's initialisers may follow). The plant's field table
(`Visit` in models/hydtune/plant_fields.h) is exempt: it is one line per field, by design.
The CTest quick tier runs it at 80 over the product code (house.function_lengths)."""
import re, sys, os
EXEMPT = {("plant_fields.h", "Visit")}
def strip(src):
    # remove comments and string literals (keep newlines)
    out=[];i=0;n=len(src)
    while i<n:
        c=src[i]
        if src.startswith('//',i):
            j=src.find('\n',i); j=n if j<0 else j; i=j; continue
        if src.startswith('/*',i):
            j=src.find('*/',i+2); seg=src[i:j+2]; out.append('\n'*seg.count('\n')); i=j+2; continue
        m=re.match(r'R"([^(]*)\(',src[i:i+20])
        if m:
            end=')'+m.group(1)+'"'; j=src.find(end,i+len(m.group(0))); seg=src[i:j+len(end)]
            out.append('""'+'\n'*seg.count('\n')); i=j+len(end); continue
        if c=='"' or (c=="'" and not (i>0 and (src[i-1].isalnum()))):
            q=c;j=i+1
            while j<n and src[j]!=q:
                j+= 2 if src[j]=='\\' else 1
            out.append(q+q); i=j+1; continue
        out.append(c); i+=1
    return ''.join(out)
KW=('if','for','while','switch','catch','do','else','return','namespace','struct','class','enum','union','extern')
def funcs(path):
    s=strip(open(path,errors='replace').read())
    res=[];stack=[];line=1;last=0
    for i,c in enumerate(s):
        if c=='\n': line+=1
        elif c=='{':
            head=s[last:i]; h=' '.join(head.split())
            isf=False
            if ')' in h and '(' in h:
                first=re.match(r'[A-Za-z_]+',h.strip())
                word=first.group(0) if first else ''
                tail=h[h.rfind(')'):]
                if word not in KW and not re.search(r'\]\s*\(.*\)\s*(mutable)?\s*(->.*)?$',h) and not re.search(r'=\s*\[',h) and '[' not in h[-3:]:
                    if not re.search(r'\b(if|for|while|switch|catch)\s*\(', h.split(';')[-1][:40]) and not h.endswith('= {'):
                        isf=re.search(r'\)\s*(const|override|final|noexcept|mutable|&|\s)*(->\s*[\w:<>,\s*&]+)?\s*$',h) is not None or re.search(r'\)\s*:\s*\w',h) is not None
            name=''
            if isf:
                m=re.findall(r'([~\w:]+)\s*\(',h)
                name=m[0] if m else '?'
                if name in KW: isf=False
            stack.append((isf,line,name)); last=i+1
        elif c=='}':
            if stack:
                isf,l0,name=stack.pop()
                if isf: res.append((line-l0-1,name,l0))
            last=i+1
        elif c==';': last=i+1
    return res
def main():
    if len(sys.argv) < 3:
        sys.exit("usage: function_lengths.py LIMIT DIR...")
    lim = int(sys.argv[1])
    long_ones = []
    for r in sys.argv[2:]:
        for dp, dn, fn in os.walk(r):
            dn[:] = [d for d in dn if not d.startswith("build")]
            for f in sorted(fn):
                if not f.endswith((".cpp", ".h", ".c")):
                    continue
                p = os.path.join(dp, f)
                for n, name, l0 in funcs(p):
                    if n > lim and (f, name) not in EXEMPT:
                        long_ones.append(f"{n:4d} lines  {p}:{l0}  {name}")
    for l in sorted(long_ones, reverse=True):
        print(l)
    print(f"function_lengths: {len(long_ones)} function(s) over {lim} lines")
    sys.exit(1 if long_ones else 0)

main()
