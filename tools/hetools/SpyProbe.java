/* SpyProbe — runs the real lcm-spy (lcm.spy.Spy, same JVM, same subscriber and type database) and
 * reports what it decoded, for headless tests: lcm-spy itself prints nothing when it decodes a
 * message, but its subscriber stores the decoded object in ChannelData.last (and counts failures
 * in ChannelData.nerrors), so reading its channel table is direct evidence of decoding.
 *
 * usage: java -cp lcm.jar:jchart2d.jar:types.jar SpyProbe.java URL SECONDS EXPECT_CHANNELS
 * Prints one line per channel, "SPY-PROBE channel=... type=... received=... errors=... decoded=yes|no",
 * then "SPY-PROBE decoded K of N channels"; exits 0 once EXPECT_CHANNELS channels are decoded
 * (or any channel if EXPECT_CHANNELS is 0) within SECONDS, else 1. */
import java.lang.reflect.Field;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;

public class SpyProbe {
  public static void main(String[] args) throws Exception {
    if (args.length != 3) {
      System.err.println("usage: SpyProbe URL SECONDS EXPECT_CHANNELS");
      System.exit(2);
    }
    String url = args[0];
    long deadline = System.currentTimeMillis() + (long) (Double.parseDouble(args[1]) * 1000);
    int expect = Integer.parseInt(args[2]);
    lcm.spy.Spy spy = new lcm.spy.Spy(url);
    Field f = lcm.spy.Spy.class.getDeclaredField("channelMap");
    f.setAccessible(true);
    @SuppressWarnings("unchecked")
    HashMap<String, lcm.spy.ChannelData> map = (HashMap<String, lcm.spy.ChannelData>) f.get(spy);
    List<lcm.spy.ChannelData> snap = new ArrayList<>();
    int decoded = 0;
    while (true) {
      synchronized (map) {
        snap = new ArrayList<>(map.values());
      }
      decoded = 0;
      for (lcm.spy.ChannelData cd : snap)
        if (cd.last != null) decoded++;
      boolean done = expect > 0 ? decoded >= expect : decoded > 0;
      if (done || System.currentTimeMillis() > deadline) break;
      Thread.sleep(200);
    }
    snap.sort((a, b) -> a.name.compareTo(b.name));
    for (lcm.spy.ChannelData cd : snap)
      System.out.println("SPY-PROBE channel=" + cd.name + " type=" + (cd.cls == null ? "unknown" : cd.cls.getName())
          + " received=" + cd.nreceived + " errors=" + cd.nerrors + " decoded=" + (cd.last != null ? "yes" : "no"));
    System.out.println("SPY-PROBE decoded " + decoded + " of " + snap.size() + " channels");
    System.out.flush();
    boolean ok = expect > 0 ? decoded >= expect : decoded > 0;
    System.exit(ok ? 0 : 1);
  }
}
