// Decodes live LCM traffic the way lcm-spy does: the class of each message is looked up by its
// fingerprint in lcm.spy.LCMTypeDatabase (which scans the classpath, i.e. our types jar), then
// decoded with the generated constructor. Prints one line per channel:
//   CHANNEL TYPE utime=... field=...
// Usage: java -cp hyq_types.jar:lcm.jar:. SpyDecodeCheck URL TIMEOUT_S CHANNEL...
// Exits 0 once every named channel decoded, 1 on timeout, 2 on an undecodable message.
import java.io.DataInputStream;
import java.io.IOException;
import java.lang.reflect.Field;
import java.util.Set;
import java.util.TreeSet;
import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;
import lcm.spy.LCMTypeDatabase;

public class SpyDecodeCheck implements LCMSubscriber {
    private final LCMTypeDatabase db = new LCMTypeDatabase();
    private final Set<String> waiting = new TreeSet<>();
    private volatile int failures = 0;

    SpyDecodeCheck(String[] channels) {
        for (String c : channels) waiting.add(c);
    }

    private static String describe(Object o) throws IllegalAccessException {
        StringBuilder sb = new StringBuilder(o.getClass().getName());
        for (Field f : o.getClass().getFields()) {
            if (java.lang.reflect.Modifier.isStatic(f.getModifiers())) continue;
            Object v = f.get(o);
            String s;
            if (v instanceof double[]) s = Double.toString(((double[]) v)[0]) + ",...";
            else if (v instanceof byte[]) s = "[" + ((byte[]) v).length + " bytes]";
            else if (v instanceof long[]) s = Long.toString(((long[]) v)[0]) + ",...";
            else if (v instanceof int[]) s = Integer.toString(((int[]) v)[0]) + ",...";
            else s = String.valueOf(v);
            sb.append(' ').append(f.getName()).append('=').append(s);
        }
        return sb.toString();
    }

    public synchronized void messageReceived(LCM lcm, String channel, LCMDataInputStream ins) {
        try {
            byte[] data = new byte[ins.available()];
            ins.readFully(data);
            long fp = new DataInputStream(new java.io.ByteArrayInputStream(data)).readLong();
            Class<?> cls = db.getClassByFingerprint(fp);
            if (cls == null) {
                System.out.printf("%s UNKNOWN fingerprint %016x%n", channel, fp);
                failures++;
                return;
            }
            Object msg = cls.getConstructor(byte[].class).newInstance((Object) data);
            if (waiting.remove(channel)) System.out.println(channel + " " + describe(msg));
        } catch (IOException | ReflectiveOperationException e) {
            System.out.println(channel + " DECODE-ERROR " + e);
            failures++;
        }
    }

    public static void main(String[] args) throws Exception {
        if (args.length < 3) {
            System.err.println("usage: SpyDecodeCheck URL TIMEOUT_S CHANNEL...");
            System.exit(2);
        }
        String[] channels = java.util.Arrays.copyOfRange(args, 2, args.length);
        SpyDecodeCheck check = new SpyDecodeCheck(channels);
        LCM lcm = new LCM(args[0]);
        lcm.subscribeAll(check);
        System.out.println("READY");
        System.out.flush();
        long deadline = System.currentTimeMillis() + (long) (Double.parseDouble(args[1]) * 1000);
        while (System.currentTimeMillis() < deadline) {
            synchronized (check) {
                if (check.failures > 0) System.exit(2);
                if (check.waiting.isEmpty()) System.exit(0);
            }
            Thread.sleep(20);
        }
        System.out.println("TIMEOUT waiting for " + check.waiting);
        System.exit(1);
    }
}
