import numpy as np, math
V=[];F=[]
for line in open('/work/main/fixtures/cornell/cornell_box.obj'):
    p=line.split()
    if not p: continue
    if p[0]=='v': V.append([float(x) for x in p[1:4]])
    elif p[0]=='f':
        idx=[int(t.split('/')[0]) for t in p[1:]]
        idx=[i-1 if i>0 else len(V)+i for i in idx]
        for k in range(1,len(idx)-1): F.append((idx[0],idx[k],idx[k+1]))
V=np.array(V); used=sorted(set(i for f in F for i in f))
mn=V[used].min(0); mx=V[used].max(0); c=(mn+mx)/2; r=np.linalg.norm(mx-mn)/2
fov=math.radians(45); half=fov/2; d=r/math.sin(half)
yaw,pitch=math.radians(180),math.radians(10)
dirv=np.array([math.sin(yaw)*math.cos(pitch), math.sin(pitch), math.cos(yaw)*math.cos(pitch)])
eye=c+dirv*d
f=(c-eye); f/=np.linalg.norm(f); s=np.cross(f,[0,1,0]); s/=np.linalg.norm(s); u=np.cross(s,f)
view=np.array([[*s,-s@eye],[*u,-u@eye],[*-f,f@eye],[0,0,0,1]])
near=max(d-1.5*r,0.01*r); far=d+1.5*r
h=1/math.tan(half); proj=np.array([[h,0,0,0],[0,-h,0,0],[0,0,far/(near-far),near*far/(near-far)],[0,0,-1,0]])
W=H=256
P=np.c_[V,np.ones(len(V))]@(proj@view).T
sx=(P[:,0]/P[:,3]*0.5+0.5)*W; sy=(P[:,1]/P[:,3]*0.5+0.5)*H; sz=P[:,2]/P[:,3]
def cover(x,y):
    best=None
    for ti,(a,b,cc) in enumerate(F):
        xa,ya,xb,yb,xc,yc=sx[a],sy[a],sx[b],sy[b],sx[cc],sy[cc]
        den=(yb-yc)*(xa-xc)+(xc-xb)*(ya-yc)
        if abs(den)<1e-12: continue
        l1=((yb-yc)*(x-xc)+(xc-xb)*(y-yc))/den; l2=((yc-ya)*(x-xc)+(xa-xc)*(y-yc))/den; l3=1-l1-l2
        if min(l1,l2,l3)>=0:
            z=l1*sz[a]+l2*sz[b]+l3*sz[cc]
            if best is None or z<best[0]: best=(z,ti)
    return best[1] if best else None
S4=[(0.375,0.125),(0.875,0.375),(0.125,0.625),(0.625,0.875)]
for (px,py) in [(84,120),(84,126),(131,133),(124,166)]:
    print((px,py),'centre',cover(px+0.5,py+0.5),'4x',[cover(px+a,py+b) for a,b in S4], 'left',cover(px-0.5,py+0.5),'right',cover(px+1.5,py+0.5))
def edge_x(y, x0, x1):
    a=cover(x0,y)
    for i in range(4000):
        x=x0+(x1-x0)*i/4000
        if cover(x,y)!=a: return x
for y in (120.125,120.375,120.625,120.875,120.5):
    print(y, edge_x(y,83.5,86))
print('---')
for (px,py) in [(176,193),(176,184),(85,149),(124,200)]:
    print((px,py),'centre',cover(px+0.5,py+0.5),'4x',[cover(px+a,py+b) for a,b in S4], 'left',cover(px-0.5,py+0.5),'right',cover(px+1.5,py+0.5))
